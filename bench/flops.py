"""Flop model of one step of the fast path (sins_strapdown::fast), per
realisation: every multiply, add, subtract, divide and square root counts
one (no fused multiply-adds are used). It mirrors the loops of
crates/strapdown/src/fast/kernel.rs.   python3 bench/flops.py"""

NL, NQ = 16, 7
PHI = 98  # one evaluation of the nonlinear increments (kernel::phi)


def chol(rows, cols):
    f = 0
    for i in range(rows):
        for j in range(min(i, cols - 1) + 1):
            f += 2 * j + (2 if i == j else 1)
    return f


def predict(n):
    f = {"cholesky of P": chol(n, n)}
    ev = PHI
    for i in range(NL):
        # sigma points, two evaluations, deviations from the centre, D
        ev += 3 * (16 - max(i, 6)) + 2 * PHI + 2 * NQ + NQ
    f["33 evaluations of phi (+ sigma points, deviations)"] = ev
    # s1 += e+ + e-, s2 += e+ e+^T + e- e-^T (28 entries), then mean and C
    f["mean, C (7x7)"] = NL * (2 * NQ + 28 * 4) + 2 * NQ + 28 * 4
    f["G = F W gamma L D^T (n x 7)"] = sum(min(r + 1, NL) * NQ * 2 + NQ for r in range(n)) + 3 * NQ * 2
    lin = 6 * 6 + (n - 3) * 3 * 2
    adds = 0
    for i in range(n):
        adds += max(0, min(i + 1, 10) - 3)
        if 3 <= i < 10:
            adds += (i + 1) + (i - 2)
    f["x-, P- = F P F^T + G E^T + E G^T + E C E^T + Q"] = 6 + NQ + lin + adds + n
    return f


def update(n):
    f = {}
    if n == 28:
        f["cholesky of P- (rows < 22, columns < 16)"] = chol(22, NL)
        wv = sum(2 * (10 + c + 1) for c in range(3)) + sum(2 * (13 + c + 1) for c in range(3))
        f["P_xz = P- J^T, S (J P- J^T + 4th moment), z"] = 6 + 6 * 5 + 6 * n * 5 + wv + 21 * (5 + 3 * NL + 5)
    else:
        f["S, nu (linear measurement)"] = 6
    u = n * sum(2 * c + 1 for c in range(6))
    f["S = Ls Ls^T, U = P_xz Ls^-T, x update"] = chol(6, 6) + 6 + sum(2 * i + 1 for i in range(6)) + u + n * 12
    tri = n * (n + 1) // 2
    f["P = P- - U U^T (one triangle)"] = tri * 12
    f["normalise q, finiteness check"] = 12 + n + tri
    return f


for n in (16, 28):
    p, u = predict(n), update(n)
    tot = sum(p.values()) + sum(u.values())
    print(f"n = {n}: {tot} flops per realisation-step")
    for k, v in list(p.items()) + list(u.items()):
        print(f"  {v:6d}  {k}")
