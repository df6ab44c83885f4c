"""The report's section on the tuned MPC (``marse tune-mpc``, ``marse build-tube``): its
terminal region inside its feasible region in one joint's plane (Fig. 3.9) and the tube sets of
the measured mismatch (Figs. 2.17, 2.18), from the artifacts read."""

from pathlib import Path

import numpy as np

from marsecli.control.mpc import MpcProblem
from marsecli.errors import InputError
from marsecli.io.mpc_record import Tube, TunedMpc
from marsecli.report.document import Figure, Section
from marsecli.report.figures import figure
from marsecli.report.tables import holds
from marsecli.robot.arm import N_JOINTS

__all__ = ["mpc_regions"]


def mpc_regions(
    problem: MpcProblem, mpc: Path, tuned: TunedMpc, tube: Tube | None, folder: Path
) -> Section:
    """The terminal region Ω_α and the MPC's feasible region (states from which a plan reaches
    Ω_α within the horizon, found by ``marse tune-mpc`` on a grid) in a joint's (e, ė) plane,
    and the tube hulls of the measured mismatch: of the MPC file ``mpc`` (its ``problem`` and
    ``tuned`` record) and the ``tube`` record, read."""
    if tuned.feasible_ok is None or tuned.feasible_e is None or tuned.feasible_de is None:
        raise InputError(
            f"{mpc}: no feasible-region grid (tuned by an older marse)", remedy="retune"
        )
    joint = tuned.feasible_joint
    e, de = tuned.feasible_e, tuned.feasible_de
    feasible = tuned.feasible_ok != 0
    p = problem.p[joint]
    path = folder / "regions.png"
    grid_e, grid_de = np.meshgrid(e, de)
    level = np.einsum(
        "...i,ij,...j->...", np.stack([grid_e, grid_de], -1), p, np.stack([grid_e, grid_de], -1)
    )
    with figure(path, size=(6.5, 4.5)) as axes:
        ax = axes[0, 0]
        ax.contourf(grid_e, grid_de, feasible, levels=[0.5, 1.5], colors=["C0"], alpha=0.3)
        ax.contour(grid_e, grid_de, level, levels=[problem.alpha], colors=["C3"])
        ax.set_xlabel(f"e (rad), joint {joint + 1}")
        ax.set_ylabel("de/dt (rad/s)")
        ax.set_title("terminal region (red) inside the feasible region (blue)")
    blocks: list = [
        f"The MPC of {mpc} (N = {problem.horizon}, dt = {problem.dt * 1e3:.0f} ms, "
        f"alpha = {problem.alpha:.4g}). Feasible states found on a {len(de)} x {len(e)} grid: "
        f"{int(feasible.sum())}; the terminal region lies inside it: "
        f"{holds(bool(feasible[level <= problem.alpha].all()))}.",
        Figure(path, f"Joint {joint + 1}'s (e, de/dt) plane: Fig. 3.9's regions from this run"),
    ]
    if tube is not None:
        blocks.append(_tube_figure(tube, folder))
    return Section("The MPC's terminal and feasible regions, and its tube", blocks)


def _tube_figure(tube: Tube, folder: Path) -> Figure:
    path = folder / "tubes.png"
    with figure(path, 2, 4, size=(11.0, 5.0)) as axes:
        for j in range(N_JOINTS):
            ax = axes[j // 4, j % 4]
            points = tube.mismatch[:, j]
            ax.plot(points[:, 0], points[:, 1], ".", ms=1, color="0.6")
            hull = tube.vertices[j][~np.isnan(tube.vertices[j, :, 0])]
            closed = np.vstack([hull, hull[:1]])
            ax.plot(closed[:, 0], closed[:, 1], "C0", lw=1.2)
            a, b = tube.ellipse_a[j], tube.ellipse_b[j]
            angle = np.linspace(0, 2 * np.pi, 200)
            circle = np.stack([np.cos(angle), np.sin(angle)], 1)
            ellipse = np.linalg.solve(a, (circle - b).T).T
            ax.plot(ellipse[:, 0], ellipse[:, 1], "C3", lw=1)
            ax.set_title(f"joint {j + 1}", fontsize=9)
            ax.tick_params(labelsize=7)
        axes[1, 3].axis("off")
    return Figure(
        path,
        "Tube sets of the measured one-step mismatch (position, velocity) per joint: convex "
        "hull (blue, Fig. 2.17) and minimum-volume ellipse (red, Fig. 2.18), from a simulated "
        "trial",
    )
