# Paper-scale benchmarks are added here.
