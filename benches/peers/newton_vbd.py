"""NVIDIA newton's SolverVBD on CPU on the issue-11 cube, for benches/newton.rs `vbd`.

The mesh is ergon's `tet_box([n; 3], 1 m)` rebuilt vertex for vertex and tet for tet
(6 tets per cube), Lamé from E = 5e5 Pa, nu = 0.4, density 1000, no damping, the x = 0
vertices fixed (mass 0, inactive), gravity -9.81 z, h = 1/60 s, one frame from rest,
no contacts. newton's tet energy is its stable Neo-Hookean (Smith et al. 2018), in
float32; ergon's is the ln J Neo-Hookean in float64, so the two converged solutions
differ slightly: the error is reported against both newton's own converged frame
(`--converged` sweeps) and, when given, ergon's converged Newton step
(`--reference`, written by `ERGON_VBD_DUMP=path cargo bench --bench newton`).

Outside the repository:  python3 -m venv /work/venv-newton
                         /work/venv-newton/bin/pip install newton==1.8.0
Run:  /work/venv-newton/bin/python benches/peers/newton_vbd.py --sweeps 10,100
"""

import argparse
import time

import numpy as np
import warp as wp

import newton


def tet_box(n):
    idx = lambda i, j, k: i + (n + 1) * (j + (n + 1) * k)
    verts = np.array(
        [[i / n, j / n, k / n] for k in range(n + 1) for j in range(n + 1) for i in range(n + 1)]
    )
    perms = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]]
    tets = []
    for k in range(n):
        for j in range(n):
            for i in range(n):
                for p in perms:
                    c = [0, 0, 0]
                    t = [idx(i, j, k)] * 4
                    for step, axis in enumerate(p):
                        c[axis] = 1
                        t[step + 1] = idx(i + c[0], j + c[1], k + c[2])
                    e = [verts[t[a]] - verts[t[0]] for a in (1, 2, 3)]
                    if np.linalg.det(np.column_stack(e)) < 0.0:
                        t[2], t[3] = t[3], t[2]
                    tets.append(t)
    return verts, np.array(tets)


def build(n, young=5e5, poisson=0.4):
    verts, tets = tet_box(n)
    mu = young / (2 * (1 + poisson))
    lam = young * poisson / ((1 + poisson) * (1 - 2 * poisson))
    builder = newton.ModelBuilder(gravity=(0.0, 0.0, -9.81))
    builder.add_soft_mesh(
        pos=wp.vec3(0.0, 0.0, 0.0),
        rot=wp.quat_identity(),
        scale=1.0,
        vel=wp.vec3(0.0, 0.0, 0.0),
        vertices=[wp.vec3(*v) for v in verts],
        indices=tets.flatten().tolist(),
        density=1000.0,
        k_mu=mu,
        k_lambda=lam,
        k_damp=0.0,
    )
    for v in range(len(verts)):
        if verts[v][0] == 0.0:
            builder.particle_mass[v] = 0.0
            builder.particle_flags[v] = builder.particle_flags[v] & ~newton.ParticleFlags.ACTIVE
    builder.color()
    model = builder.finalize(device="cpu")
    return model, verts, len(tets)


def frame(model, sweeps, h):
    solver = newton.solvers.SolverVBD(model=model, iterations=sweeps, particle_enable_self_contact=False)
    s0, s1 = model.state(), model.state()
    control = model.control()
    s0.clear_forces()
    t = time.perf_counter()
    solver.step(s0, s1, control, None, h)
    wp.synchronize()
    return time.perf_counter() - t, s1.particle_q.numpy().astype(np.float64)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--sweeps", default="10,100")
    ap.add_argument("--converged", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--reference", default=None)
    args = ap.parse_args()
    wp.init()
    h = 1.0 / 60.0
    model, x0, ntets = build(args.n)
    print(f"newton {newton.__version__}, warp {wp.__version__}, {ntets} tets, CPU")
    frame(model, 1, h)  # compile the kernels
    _, conv = frame(model, args.converged, h)
    refs = {"newton %d sweeps" % args.converged: conv}
    if args.reference:
        refs["ergon Newton"] = np.loadtxt(args.reference)
    for name, ref in refs.items():
        print(f"reference {name}: |x_ref - x0| = {np.linalg.norm(ref - x0):.4e}")
    if args.reference:
        print(
            "newton converged vs ergon Newton: %.2f%%"
            % (100 * np.linalg.norm(conv - refs["ergon Newton"]) / np.linalg.norm(refs["ergon Newton"] - x0))
        )
    for sweeps in [int(s) for s in args.sweeps.split(",")]:
        times = []
        for _ in range(args.repeat):
            t, x = frame(model, sweeps, h)
            times.append(t)
        errs = ", ".join(
            f"error vs {name} {100 * np.linalg.norm(x - ref) / np.linalg.norm(ref - x0):.2f}%"
            for name, ref in refs.items()
        )
        print(f"SolverVBD {sweeps} sweeps: frame {min(times):.3f} s (min of {args.repeat}; all {', '.join('%.3f' % t for t in times)}), {errs}")


if __name__ == "__main__":
    main()
