"""Export the machine's axis drives as an FMI co-simulation FMU.

The FMU is one zip: ``modelDescription.xml`` (FMI 3.0 or 2.0), the binary
``binaries/x86_64-linux/minimill.so`` (FMI 3) or ``binaries/linux64/minimill.so``
(FMI 2) — crates/minimill-fmu compiled when minimill was installed and
embedded in ``minimill._core``; it needs neither Python nor cargo where it
runs — and ``resources/minimill.txt``, the machine's values that the binary
reads at instantiation. The variables, their units and what is exact are in
docs/fmu.md. This module only assembles the files; the variable list and the
description are written by the Rust crate, the one place that also serves
them.
"""

from __future__ import annotations

import os
import platform
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

from minimill import _core
from minimill.dynamics import AXES, MachineLike

LOOPS = ("open", "closed")
FMI_VERSIONS = (2, 3)
# The FMI platform folder of each version for the one platform the binary is built for.
_PLATFORM_DIR = {3: "x86_64-linux", 2: "linux64"}


class FmuError(ValueError):
    """The FMU cannot be made (bad arguments, or no binary for this platform)."""


@dataclass(frozen=True)
class FmuExport:
    """What :func:`export_fmu` wrote."""

    path: Path
    fmi_version: int
    axes: tuple[str, ...]
    loop: str
    #: The instantiationToken (FMI 3) / guid (FMI 2), a hash of the resources.
    token: str


def _binary(data: bytes | None) -> bytes:
    if not (sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64")):
        raise FmuError(f"fmu: the FMU binary is built for Linux x86_64 only, not {sys.platform}/{platform.machine()}")
    if data is None:
        raise FmuError("fmu: this build of minimill has no FMU binary (built without the fmu-binary feature; "
                       "reinstall with `pip install .`)")
    return data


def export_fmu(
    machine: MachineLike,
    out: str | os.PathLike[str],
    *,
    axes: tuple[str, ...] = ("x",),
    loop: str = "closed",
    fmi_version: int = 3,
) -> FmuExport:
    """Write an FMU of `axes` of `machine` to `out` (replaced atomically).

    `loop="closed"`: each axis with its controller (inputs ``<axis>.position_ref``,
    ``velocity_ref``, ``acceleration_ref``, ``force``); ``"open"``: the bare drive
    (inputs ``<axis>.voltage``, ``force``). Outputs ``<axis>.position``, ``velocity``,
    ``current``, ``encoder_counts`` (and ``voltage`` with the controller inside).
    Each axis starts at rest at the machine's home position.
    """
    if not axes or any(a not in AXES for a in axes) or len(set(axes)) != len(axes):
        raise FmuError(f"axis: must be distinct axes among x, y, z, got {', '.join(axes) or 'none'}")
    if loop not in LOOPS:
        raise FmuError(f"loop: must be 'open' or 'closed', got {loop!r}")
    if fmi_version not in FMI_VERSIONS:
        raise FmuError(f"fmi-version: must be 2 or 3, got {fmi_version!r}")
    home = getattr(machine, "home_mm", None)
    x0 = [0.0 if home is None else float(home[AXES.index(a)]) / 1000.0 for a in axes]
    files = _core.fmu_files(
        [(a, machine.axis_dict(a), x) for a, x in zip(axes, x0, strict=True)],
        loop,
        float(machine.servo_rate_hz),
        seed=int(machine.seed),
        fmi_version=fmi_version,
        generation_tool=f"minimill {_core.__version__}",
    )
    binary = _binary(files["binary"])
    target = Path(out)
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise FmuError(f"{target}: directory {parent} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=parent)
    try:
        with os.fdopen(fd, "wb") as fh, zipfile.ZipFile(fh, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", files["modelDescription.xml"])
            z.writestr("resources/minimill.txt", files["resources/minimill.txt"])
            info = zipfile.ZipInfo(f"binaries/{_PLATFORM_DIR[fmi_version]}/minimill.so")
            info.external_attr = 0o755 << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, binary)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return FmuExport(path=target, fmi_version=fmi_version, axes=tuple(axes), loop=loop, token=files["token"])
