"""``synbench render DIR --cell ID --step N --output out.gif``: a stored rollout as a video."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.console import Console

from synbench.cli.help_text import Command


def render(
    results: Path = typer.Argument(..., help="Results directory (the --out of synbench run)."),
    cell: str = typer.Option(..., "--cell", help="Cell id (an unknown id lists the store's cells)."),
    step: int = typer.Option(..., "--step", help="Checkpoint, in env steps (an unknown one lists them)."),
    output: Path = typer.Option(..., "--output", "-o", help="Video file: .gif, or .mp4 with imageio-ffmpeg."),
    rollout: int = typer.Option(0, "--rollout", min=0, help="Which of the checkpoint's rollouts."),
    frames: int = typer.Option(None, "--frames", min=1, help="At most this many frames (default: all)."),
    width: int = typer.Option(480, "--width", min=16, help="Image width in pixels."),
    height: int = typer.Option(360, "--height", min=16, help="Image height in pixels."),
    fps: float = typer.Option(None, "--fps", min=0.1, help="Frames per second (default: real time, 1/dt)."),
) -> None:
    """Replay a checkpoint's evaluation rollout (same seed, stored actions) and write it as a video.

    Needs an OpenGL backend for offscreen rendering (EGL or OSMesa; MUJOCO_GL=egl on a headless machine).
    """
    from synbench.plugins import load_plugins
    from synbench.render import check_gl_backend, render_rollout

    check_gl_backend()
    result = render_rollout(
        results,
        cell,
        step,
        output,
        rollout=rollout,
        frames=frames,
        width=width,
        height=height,
        fps=fps,
        plugins=load_plugins(),
    )
    Console(stderr=True).print(
        f"{result.output}: {result.frames} frames at {result.fps:g} fps (cell {cell} @ {step} env steps, "
        f"rollout {rollout}; replayed joint positions within {result.max_qpos_error:.1e} of the stored ones)",
        highlight=False,
        markup=False,
        soft_wrap=True,
    )


def register(app: typer.Typer) -> None:
    """Add the command to ``app``."""
    app.command("render", cls=Command)(render)
