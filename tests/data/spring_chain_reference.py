"""Reference trajectory for tests/newton.rs (spring chain, implicit Euler).

A chain of 5 vertices, vertex 0 pinned at (0, 0, 30), springs
E = k/2 (|x_b - x_a| - l)^2 between consecutive vertices, gravity; 25
backward-Euler steps x_{n+1} = argmin 1/(2h^2)|x - x_n - h v_n|_M^2 + W(x),
solved by Newton on the stationarity condition with 60 significant digits
(mpmath), iterated until the update is below 1e-50. Written independently of
ergon: forces and their Jacobian are derived by hand below.

Run: python3 spring_chain_reference.py > spring_chain_reference.txt
Output: one line per step: n, then x1..x4 (3 each), then v1..v4 (3 each).
"""
from mpmath import mp, mpf, matrix, lu_solve, sqrt

mp.dps = 60
K = mpf(40)
L = mpf(1)
H = mpf(1) / 50
G = [mpf(0), mpf(0), mpf("-9.81")]
MASS = [mpf(1), mpf("0.7"), mpf("1.3"), mpf("0.9"), mpf("1.1")]
# Hung 30 m up: the gravitational energy (≈ 1.5 kJ) dwarfs the energy
# changes of the last Newton steps, as in any scene far from its origin.
Z0 = mpf(30)
START = [
    [mpf(0), mpf(0), Z0],
    [mpf("1.1"), mpf("0.2"), Z0],
    [mpf("1.6"), mpf("1.1"), Z0 + mpf("0.3")],
    [mpf("2.5"), mpf("1.4"), Z0 - mpf("0.2")],
    [mpf("3.2"), mpf("2.3"), Z0 + mpf("0.1")],
]
N = len(START)


def residual_and_jacobian(x, x_hat):
    """r = M(x - x_hat)/h^2 - f(x) on the free vertices, and dr/dx."""
    m = 3 * (N - 1)
    r = matrix(m, 1)
    jac = matrix(m, m)
    for a in range(1, N):
        for i in range(3):
            r[3 * (a - 1) + i] = MASS[a] * (x[a][i] - x_hat[a][i]) / H**2 - MASS[a] * G[i]
            jac[3 * (a - 1) + i, 3 * (a - 1) + i] += MASS[a] / H**2
    for a in range(N - 1):
        b = a + 1
        e = [x[b][i] - x[a][i] for i in range(3)]
        length = sqrt(sum(c * c for c in e))
        # dE/dx_b = k (len - l) e/len; dE/dx_a = -that.
        t = [K * (length - L) * c / length for c in e]
        # d^2E/dx_b^2 = k[(1 - l/len) I + (l/len) u u^T]
        u = [c / length for c in e]
        stiff = [[K * ((1 - L / length) * (1 if i == j else 0) + (L / length) * u[i] * u[j])
                  for j in range(3)] for i in range(3)]
        for v, sign in ((a, -1), (b, 1)):
            if v == 0:
                continue
            for i in range(3):
                r[3 * (v - 1) + i] += sign * t[i]
        for v in (a, b):
            for w in (a, b):
                if v == 0 or w == 0:
                    continue
                s = 1 if v == w else -1
                for i in range(3):
                    for j in range(3):
                        jac[3 * (v - 1) + i, 3 * (w - 1) + j] += s * stiff[i][j]
    return r, jac


def main():
    x = [p[:] for p in START]
    v = [[mpf(0)] * 3 for _ in range(N)]
    for n in range(1, 26):
        x_hat = [[x[a][i] + H * v[a][i] for i in range(3)] for a in range(N)]
        y = [p[:] for p in x_hat]
        for _ in range(100):
            r, jac = residual_and_jacobian(y, x_hat)
            d = lu_solve(jac, -r)
            for a in range(1, N):
                for i in range(3):
                    y[a][i] += d[3 * (a - 1) + i]
            if max(abs(c) for c in d) < mpf(10) ** -50:
                break
        else:
            raise RuntimeError("reference Newton did not converge")
        v = [[(y[a][i] - x[a][i]) / H for i in range(3)] for a in range(N)]
        x = y
        values = [x[a][i] for a in range(1, N) for i in range(3)]
        values += [v[a][i] for a in range(1, N) for i in range(3)]
        print(n, " ".join(mp.nstr(c, 25, min_fixed=-1, max_fixed=-1) for c in values))


main()
