"""Damage localization: L1 with the sign constraint s <= 0 finds damaged members where least squares cannot.

A 3D space truss (a box girder of ``--bays`` bays, pinned at both ends), one
group per member (p = 13 per bay - 5, 112 for the default 9 bays), every member
EA = 1000 and unit nodal masses. Three members lose 20-40 % of their stiffness.
The first mode of the damaged truss is "measured" at a subset of DOFs (the
lateral and vertical DOFs of every free node, 64 of the 96 DOFs for 9 bays)
with Gaussian noise: 0.1 % of each mode's peak on the shapes, 1 % on the
frequency, so that q = r m = 64 < p: plain least squares is underdetermined
(it raises IdentifiabilityError, and its minimum-norm solution smears the
change over many members). L1 with ``sign="nonpositive"`` (damage only lowers
stiffness), on equations whitened by the covariance this noise implies
(``cu.weights.measurement_noise``), picks the damaged members. At 1 % shape
noise it no longer does (printed too): the shape noise enters ``r`` through
``K E``, which here outweighs the damage's signature.

The measured modes are those of the damaged truss's test-analysis model (the
Guyan reduction built from the undamaged truss, as the update uses), so that
the example shows the localization itself, not the reduction error.

Run:  python examples/damage_localization.py [--bays 9] [--shape-noise 0.001] [--trials 20] [--plot damage.png]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.linalg

import cvxupdate as cu
from cvxupdate.elements import Bar, assemble

#: The damaged members, as fractions of the member list (m017, m040, m074 for
#: 9 bays), and their stiffness loss (fraction of EA).
DAMAGE = ((0.152, 0.30), (0.357, 0.20), (0.661, 0.40))


def box_truss(bays: int = 9, length: float = 1.0, width: float = 1.0, height: float = 1.0) -> cu.ParameterizedModel:
    """A box-girder space truss: 4 chords, diagonals on its 4 faces, braced square frames; one group per member.

    Stations ``0..bays`` along x, 4 nodes each (corners of a square section);
    both end stations are pinned. Every bay is a cube braced by one diagonal
    per face, hence rigid.
    """
    corners = [(0.0, 0.0), (width, 0.0), (width, height), (0.0, height)]
    coordinates = np.array([(i * length, y, z) for i in range(bays + 1) for y, z in corners])

    def node(station: int, corner: int) -> int:
        return 4 * station + corner

    pairs = []
    for i in range(bays + 1):
        if 0 < i < bays:  # the frames of the pinned end stations carry no load
            pairs += [(node(i, c), node(i, (c + 1) % 4)) for c in range(4)]  # the square frame
            pairs.append((node(i, 0), node(i, 2)))  # its diagonal
        if i < bays:
            pairs += [(node(i, c), node(i + 1, c)) for c in range(4)]  # chords
            pairs += [(node(i, c), node(i + 1, (c + 1) % 4)) for c in range(4)]  # face diagonals
    names = [f"m{k:03d}" for k in range(len(pairs))]
    bars = [Bar(name, a, b) for name, (a, b) in zip(names, pairs, strict=True)]
    constrained = [3 * node(i, c) + d for i in (0, bays) for c in range(4) for d in range(3)]
    masses = np.ones(3 * coordinates.shape[0])
    return assemble(bars, masses, dict.fromkeys(names, 1000.0), coordinates=coordinates, constrained=constrained)


def test_dofs(model: cu.ParameterizedModel, bays: int) -> np.ndarray:
    """The y and z DOFs of every free node (stations 1..bays-1, in the model's numbering); x is not measured."""
    # The model keeps the DOFs of stations 1..bays-1 in order: 12 per station, 3 per node.
    return np.array([12 * (i - 1) + 3 * c + d for i in range(1, bays) for c in range(4) for d in (1, 2)])


def tam_modes(model: cu.ParameterizedModel, theta: np.ndarray, dofs: np.ndarray, n_modes: int) -> cu.ModalData:
    """Mass-normalized modes of the Guyan TAM (T from the nominal model) with the stiffness K(theta)."""
    reduction = cu.guyan(model, dofs)
    tam = reduction.reduced_model(model)
    mass = tam.mass.toarray()
    values, vectors = scipy.linalg.eigh(tam.stiffness(theta).toarray(), mass, subset_by_index=(0, n_modes - 1))
    return cu.ModalData(vectors, values, dofs)


def damage(model: cu.ParameterizedModel) -> dict[str, float]:
    """The damaged member names and their losses, for a truss of any size."""
    return {model.names[round(at * model.n_groups)]: loss for at, loss in DAMAGE}


def damaged_theta(model: cu.ParameterizedModel) -> np.ndarray:
    theta = np.array(model.nominal)
    for name, loss in damage(model).items():
        theta[model.group_index(name)] *= 1.0 - loss
    return theta


def perturb(data: cu.ModalData, noise: tuple[float, float], rng: np.random.Generator) -> cu.ModalData:
    """Shape noise (fraction of each mode's peak) and relative frequency noise."""
    peaks = np.abs(data.shapes).max(axis=0)
    shapes = data.shapes + noise[0] * peaks * rng.standard_normal(data.shapes.shape)
    omega = data.omega * (1.0 + noise[1] * rng.standard_normal(data.n_modes))
    return cu.ModalData.from_omega(shapes, omega, data.dofs)


def localize(model, data, reduction, lam, noise):
    """L1 + sign fit, whitened by the noise's covariance; return the relative changes s_j / theta0_j and the result."""
    weights = cu.weights.measurement_noise(data, shapes=noise[0], frequencies=noise[1])
    res = cu.update(
        model,
        data,
        reduction=reduction,
        method="cvxpy",
        regularization="l1",
        lam=lam,
        sign="nonpositive",
        weights=weights,
    )
    return res.s / model.nominal, res


def found(change: np.ndarray, damaged: np.ndarray) -> bool:
    """The damaged groups are the largest identified reductions."""
    top = np.argsort(change)[: damaged.size]
    return set(top.tolist()) == set(damaged.tolist())


def trials(model, clean, reduction, damaged, noise, count, rng):
    """lam by GCV on the first trial, then kept; return the hit count, the first fit and its lam."""
    first = perturb(clean, noise, rng)
    change, res = localize(model, first, reduction, "gcv", noise)
    hits = int(found(change, damaged))
    for _ in range(count - 1):
        hits += found(localize(model, perturb(clean, noise, rng), reduction, res.lam, noise)[0], damaged)
    return hits, first, change, res


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bays", type=int, default=9)
    parser.add_argument("--modes", type=int, default=1)
    parser.add_argument("--shape-noise", type=float, default=0.001)
    parser.add_argument("--frequency-noise", type=float, default=0.01)
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--plot", default="damage_localization.png")
    args = parser.parse_args()

    model = box_truss(args.bays)
    dofs = test_dofs(model, args.bays)
    theta = damaged_theta(model)
    damaged = np.array([model.group_index(name) for name in damage(model)])
    clean = tam_modes(model, theta, dofs, args.modes)
    reduction = cu.guyan(model, dofs)
    rng = np.random.default_rng(args.seed)
    q, p = dofs.size * args.modes, model.n_groups
    print(
        f"space truss: {model.n_dof} DOFs, p = {p} groups (one per member), {dofs.size} test DOFs x {args.modes} modes"
    )
    print(f"q = {q} equations, p = {p}; damaged {', '.join(f'{k} -{v:.0%}' for k, v in damage(model).items())}")
    noise = (args.shape_noise, args.frequency_noise)
    start = time.perf_counter()
    hits, first, change, res = trials(model, clean, reduction, damaged, noise, args.trials, rng)
    elapsed = time.perf_counter() - start
    try:
        cu.update(model, first, reduction=reduction, method="lstsq")
    except cu.IdentifiabilityError as exc:
        print(f"plain least squares: IdentifiabilityError: {str(exc)[:80]}...")
    system = cu.build_system(model, first, reduction, check=False)
    minimum_norm = np.linalg.lstsq(system.matrix, system.rhs, rcond=None)[0] / model.nominal
    print(
        f"noise {noise[0]:.1%} on shapes, {noise[1]:.0%} on frequencies; L1 + sign, lam by GCV on trial 1 "
        f"(lam = {res.lam:.3g}): the damaged members are the {damaged.size} largest reductions in "
        f"{hits}/{args.trials} trials ({elapsed:.1f} s); minimum-norm least squares: "
        f"{'yes' if found(minimum_norm, damaged) else 'no'} on trial 1"
    )
    heavy = (0.01, args.frequency_noise)
    heavy_hits = trials(model, clean, reduction, damaged, heavy, args.trials, rng)[0]
    print(f"noise 1.0% on shapes: {heavy_hits}/{args.trials} trials (the shape noise, through K E, swamps the damage)")
    print(f"\ntrial 1:\n{'member':>7} {'true':>8} {'L1+sign':>8} {'min-norm LS':>12}")
    order = np.argsort(change)[:6]
    for j in sorted(set(order.tolist()) | set(damaged.tolist())):
        true = theta[j] / model.nominal[j] - 1.0
        print(f"{model.names[j]:>7} {true:>8.1%} {change[j]:>8.1%} {minimum_norm[j]:>12.1%}")
    try:
        import matplotlib
    except ImportError:
        print("matplotlib is not installed: no plot (pip install 'cvxupdate[plot]')")
        return
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(11, 5.5), sharex=True)
    true = theta / model.nominal - 1.0
    for axis, values, title in (
        (axes[0], change, "L1 with s <= 0 (lam by GCV)"),
        (axes[1], minimum_norm, "least squares (minimum norm, underdetermined)"),
    ):
        axis.bar(np.arange(p), 100 * values, color="C0", label="identified")
        axis.plot(np.arange(p), 100 * true, "r_", markersize=8, label="true")
        axis.set(ylabel="change of EA, %", title=title)
        axis.legend(fontsize=8)
    axes[1].set_xlabel("member (group)")
    fig.tight_layout()
    fig.savefig(args.plot, dpi=120)
    print(f"plot saved to {args.plot}")


if __name__ == "__main__":
    main()
