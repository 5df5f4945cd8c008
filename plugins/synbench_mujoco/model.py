"""Base models and the edits that derive variants from them, all through :class:`mujoco.MjSpec`.

A robot module loads its XML with :func:`load_spec`, edits the spec in code (e.g. :func:`scale_mass` for
Heavy HalfCheetah) and hands it to :class:`synbench_mujoco.env.MujocoRobotEnv`, which compiles it. The XML
files are never edited to make a variant, so every variant is one function call away from its base.

:func:`asset_path` is the one place that knows where the shipped XML files are.
"""

from __future__ import annotations

import atexit
import contextlib
import math
from importlib import resources
from pathlib import Path

import mujoco

__all__ = ["asset_path", "available_assets", "freeze_inertials", "load_spec", "scale_mass"]

_PACKAGE = __name__.rpartition(".")[0]
_FOLDER = "assets"
_extracted = contextlib.ExitStack()  # files extracted from a zipped install, kept until exit
atexit.register(_extracted.close)


def available_assets() -> tuple[str, ...]:
    """Names of the XML files shipped in ``synbench_mujoco/assets``, sorted."""
    folder = resources.files(_PACKAGE) / _FOLDER
    if not folder.is_dir():
        return ()
    return tuple(sorted(entry.name for entry in folder.iterdir() if entry.name.endswith(".xml")))


def asset_path(name: str) -> Path:
    """Return a filesystem path to the shipped asset ``name`` (e.g. ``"half_cheetah.xml"``).

    Uses :mod:`importlib.resources`, so it works from a source checkout, an editable install and a
    regular (wheel) install alike.

    Args:
        name: file name inside the package's ``assets`` folder.

    Returns:
        An absolute path to a real file, which MuJoCo can open (and resolve relative includes or meshes
        from). From a zipped install the file is extracted to a temporary folder that is kept until exit.

    Raises:
        FileNotFoundError: the asset is not shipped; the message lists the assets that are.
    """
    resource = resources.files(_PACKAGE) / _FOLDER / name
    if not resource.is_file():
        shipped = ", ".join(available_assets()) or "(none)"
        raise FileNotFoundError(
            f"synbench_mujoco: no asset '{name}' in {_PACKAGE}/{_FOLDER}; shipped assets: {shipped}. "
            "If a file that should ship is missing, the installation is incomplete: reinstall synbench."
        )
    if isinstance(resource, Path):
        return resource.resolve()
    return Path(_extracted.enter_context(resources.as_file(resource)))


def load_spec(name: str) -> mujoco.MjSpec:
    """Parse the shipped asset ``name`` into a spec whose body inertials are explicit.

    The inertials are frozen with :func:`freeze_inertials`, so the result compiles to exactly the model
    that ``mujoco.MjModel.from_xml_path`` builds from the file (bit for bit), without the compiler's
    deprecated ``settotalmass`` step, and mass edits act directly on the bodies.

    Args:
        name: file name inside the package's ``assets`` folder.

    Raises:
        FileNotFoundError: from :func:`asset_path`.
    """
    spec = mujoco.MjSpec.from_file(str(asset_path(name)))
    freeze_inertials(spec)
    return spec


def freeze_inertials(spec: mujoco.MjSpec) -> None:
    """Make every body's mass, inertia and inertial frame explicit in ``spec``, in place.

    Reproduces what the compiler would infer: inertials from geoms (``inertiafromgeom``), then the
    proportional rescaling of every mass and inertia to ``compiler.settotalmass`` (which this function
    then clears). Afterwards ``compiler.inertiafromgeom`` is ``auto`` and every body is
    ``explicitinertial``, so scaling ``body.mass`` and ``body.inertia`` scales the compiled model.
    Idempotent.

    Args:
        spec: the spec to edit.
    """
    compiler = spec.compiler
    bodies = spec.bodies[1:]  # the world body has no inertial
    if compiler.inertiafromgeom == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE:
        for body in bodies:  # "true" ignores explicit inertials: infer every body from its geoms
            body.explicitinertial = False
    compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_AUTO
    for body in bodies:
        if not body.explicitinertial:
            spec.adopt_inertial(body)
    if compiler.settotalmass > 0:
        # The compiler's rule: one ratio, applied to every body's mass and inertia alike.
        _scale_inertials(bodies, compiler.settotalmass / sum(body.mass for body in bodies))
        compiler.settotalmass = -1.0


def scale_mass(spec: mujoco.MjSpec, factor: float) -> None:
    """Multiply every body's mass and rotational inertia by ``factor``, in place.

    The inertial frames (centres of mass, principal axes), geometry, joints and actuators (gears) are
    unchanged, so the total mass scales by ``factor`` and the robot keeps its shape and strength.
    Heavy HalfCheetah is ``factor = 2``: the thesis's ``settotalmass = 28`` instead of 14.

    Args:
        spec: the spec to edit (its inertials are frozen first, see :func:`freeze_inertials`).
        factor: the scale, > 0.

    Raises:
        ValueError: ``factor`` is not a finite number > 0.
    """
    if not (math.isfinite(factor) and factor > 0):
        raise ValueError(f"scale_mass: factor must be a finite number > 0, got {factor!r}")
    freeze_inertials(spec)
    if factor != 1.0:
        _scale_inertials(spec.bodies[1:], factor)


def _scale_inertials(bodies: list[mujoco.MjsBody], factor: float) -> None:
    for body in bodies:
        body.mass = body.mass * factor
        body.inertia = body.inertia * factor
        if not math.isnan(body.fullinertia[0]):  # a full inertia matrix, where given, overrides inertia
            body.fullinertia = body.fullinertia * factor
