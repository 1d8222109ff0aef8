"""scikit-learn reference values for tests/stats/operating_point_test.cc.

Usage: sklearn_roc_reference.py INPUT

INPUT holds a case count, then per case a line "n tpr_level fpr_level", a line of n labels (1 =
positive, perturbed; 0 = negative, nominal) and a line of n scores. Both classes are present in
every case. For each case this prints, floats as repr (shortest round-trip):

  roc K                 then K lines "fpr tpr": sklearn.metrics.roc_curve(y, s,
                        drop_intermediate=False), the full empirical curve
  ap V                  average_precision_score(y, s)            (AUPR-Out)
  ap_in V               average_precision_score(1 - y, -s)       (AUPR-In)
  fpr_at V              fpr[np.argmax(tpr >= tpr_level)] on the full curve
  fpr_at_openood V      the same on roc_curve's default drop_intermediate=True curve, as OpenOOD
                        calls it
  tpr_at V              max(tpr[fpr <= fpr_level])
  det V                 min(0.5 * (fpr + 1 - tpr))

Exits with status 3 and a message on stderr when numpy or scikit-learn cannot be imported.
"""

import sys

try:
    import numpy as np
    from sklearn.metrics import average_precision_score, roc_curve
except ImportError as e:  # the C++ test probes for this first; keep the failure legible anyway
    print(f"scikit-learn unavailable: {e}", file=sys.stderr)
    sys.exit(3)


def main(path):
    with open(path) as f:
        tokens = f.read().split()
    pos = 0

    def take(k):
        nonlocal pos
        out = tokens[pos:pos + k]
        pos += k
        return out

    (cases,) = take(1)
    lines = []
    for _ in range(int(cases)):
        n, tpr_level, fpr_level = take(3)
        n, tpr_level, fpr_level = int(n), float(tpr_level), float(fpr_level)
        y = np.array([int(t) for t in take(n)])
        s = np.array([float(t) for t in take(n)])
        fpr, tpr, _ = roc_curve(y, s, drop_intermediate=False)
        lines.append(f"roc {len(fpr)}")
        lines.extend(f"{float(a)!r} {float(b)!r}" for a, b in zip(fpr, tpr))
        lines.append(f"ap {float(average_precision_score(y, s))!r}")
        lines.append(f"ap_in {float(average_precision_score(1 - y, -s))!r}")
        lines.append(f"fpr_at {float(fpr[np.argmax(tpr >= tpr_level)])!r}")
        fpr_d, tpr_d, _ = roc_curve(y, s)
        lines.append(f"fpr_at_openood {float(fpr_d[np.argmax(tpr_d >= tpr_level)])!r}")
        lines.append(f"tpr_at {float(np.max(tpr[fpr <= fpr_level]))!r}")
        lines.append(f"det {float(np.min(0.5 * (fpr + (1.0 - tpr))))!r}")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1])
