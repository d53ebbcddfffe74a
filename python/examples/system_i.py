"""A small System I (Goldhirsch & Tan's sheared inelastic gas) from Python: the run with a
progress bar, T against collisions per particle, and the likelihood fit's b2(θ) of the
fluctuating velocities.

    pip install ./python matplotlib tqdm    # matplotlib and tqdm are optional
    python python/examples/system_i.py [OUT_FOLDER]

Without matplotlib the example prints what it would plot.
"""

import sys

import numpy as np

import granular_edmd as ge


def fluctuating(frame, box, strips=50):
    """Velocities less the mean velocity of their horizontal strip (the shear profile)."""
    y, v = frame["positions"][:, 1], frame["velocities"]
    k = np.minimum((y / box[1] * strips).astype(int), strips - 1)
    mean = np.zeros((strips, 2))
    for c in range(2):
        mean[:, c] = np.bincount(k, v[:, c], strips) / np.maximum(np.bincount(k, None, strips), 1)
    return v - mean[k]


def b_of_theta(block, i, theta):
    """b_i(θ) of the likelihood fit's free form: Σ_j cos_j cos 2jθ + sin_j sin 2jθ."""
    free = block["free"][i]
    return sum(
        c * np.cos(2 * j * theta) + s * np.sin(2 * j * theta)
        for j, (c, s) in enumerate(zip(free["cos"], free["sin"]))
    )


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "out/system_i_python"
    scene = ge.Scene.bundled("system_i")
    scene.update(
        {
            "system.n_particles": 20000,
            "run.transient_collisions_per_particle": 20,
            "run.sampling_collisions_per_particle": 40,
            "measure.snapshots": 8,
        }
    )
    result = ge.run(scene, out=out, progress=True)
    t = result.summary["temperature"]
    print(f"T = {t['mean']:.4g} ± {t['stderr']:.2g} in {result.summary['wall_seconds']:.1f} s")

    c = np.concatenate(
        [fluctuating(f, result.summary["box"]) for f in result.snapshots]
    )
    fit = ge.fit_f1(c, method="mle")
    theta = np.linspace(0.0, np.pi, 181)
    b2 = b_of_theta(fit, 2, theta)
    print(f"likelihood fit of {len(c)} velocities: J = {fit['harmonics']}, "
          f"b2(θ) from {b2.min():.4g} to {b2.max():.4g}")

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        series = result.series
        for row in series[:: max(len(series) // 10, 1)]:
            print(f"collisions/particle {row[0]:7.1f}  T {row[1]:.5g}")
        return
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    left.plot(result.series[:, 0], result.series[:, 1])
    left.set_xlabel("collisions per particle")
    left.set_ylabel("T")
    right.plot(np.degrees(theta), b2)
    right.set_xlabel("θ (degrees)")
    right.set_ylabel("b2(θ)")
    fig.tight_layout()
    fig.savefig(f"{out}/python_example.png", dpi=120)
    print(f"wrote {out}/python_example.png")


if __name__ == "__main__":
    main()
