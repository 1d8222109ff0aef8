# The closed-loop layer's tests need a fitted model set, so they live in tests/runner.
