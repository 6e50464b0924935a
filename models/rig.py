"""Rangefinder-rig description: load and validate the YAML file of a multi-beam sensor head.

A rig lists laser rangefinders ("beams"), each with a name, the beam's zero point (origin, mm)
and its unit direction, in the sensor-head frame. **Convention:** a direction points from the
origin toward the surface, so a reading ``L`` puts the surface point at ``origin + L *
direction``. (Seed 001's Table 1 prints the opposite sign; ``models/data/seed001_rig.yaml``
stores the negated, normalised values and says so.)

Optional entries: ``mounting`` (the sensor head's pose on an effector, see :class:`Mounting`),
``datum_plane`` (the theoretical datum plane ``[a, b, c, d]``, unit normal,
``a x + b y + c z = d``), ``reading_sigma`` (the reading noise, mm) and, per beam, the 5x5
``covariance`` of a calibration with the ``direction_basis`` it refers to (see
:class:`Beam`). The file is in mm and degrees; the loaded :class:`Rig` is in mm and radians.

Example
-------
>>> rig = load_rig()
>>> rig.name, rig.names
('seed001-rig', ('LR1', 'LR2', 'LR3', 'LR4'))
>>> rig.origins[3].tolist()
[-46.34, -49.24, 117.88]
>>> round(float(rig.directions[0] @ rig.datum_plane[:3]), 6)   # toward the datum plane
-0.998331
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import yaml

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.fields import named_root, number, read_yaml, unit_vector, vector

DEFAULT_RIG = "seed001_rig.yaml"
#: Tolerance on |direction| - 1 and on the orthonormality of a direction basis.
UNIT_TOL = 1e-9
#: Order and units (in the file) of the 5 calibrated parameters of a beam.
PARAMETERS = ("x", "y", "z", "tilt1", "tilt2")
PARAMETER_UNITS = ("mm", "mm", "mm", "deg", "deg")
_TO_FILE = np.array([1.0, 1.0, 1.0, 180.0 / math.pi, 180.0 / math.pi])


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class Beam:
    """One rangefinder beam (mm, radians).

    ``covariance`` (optional, 5x5) is the calibration covariance of the parameters
    ``(x, y, z, tilt1, tilt2)``: the origin in mm and two small rotations (rad) of the
    direction, ``direction + tilt1 * basis[0] + tilt2 * basis[1]`` to first order, where
    ``basis`` (2x3) is orthonormal and orthogonal to ``direction``.
    """

    name: str
    origin: np.ndarray
    direction: np.ndarray
    covariance: np.ndarray | None = None
    basis: np.ndarray | None = None


MOUNTING_RULES = ("datum_plane_at_tool_tip",)


@dataclass(frozen=True, eq=False)
class Mounting:
    """Pose of the sensor-head frame on a link of the machine: p_link = R p_sensor + t (mm).

    Two forms. ``effector: upper`` (seed 001's rig on seed 000's gantry): the frame is the upper
    (opposed) effector's tool frame, origin at the drilling tool tip and the base frame's axes
    at the zero pose; the upper chain carries it. In the file either ``rotation`` (3x3 rows) and
    ``translation`` (mm), or ``rule: datum_plane_at_tool_tip``: the theoretical datum plane is
    the plane through the tool tip normal to the tool axis, its normal along the tool frame's +z
    (the minimal rotation), the sensor origin on that axis.

    ``link: NAME`` (any machine): the rig rides on a link of the tool chain. ``NAME`` is a joint
    of the tool chain (the link that joint moves), ``tool`` (the tool link: the whole tool
    chain) or, for a URDF machine, a URDF link of the tool chain. The link frame is the *tool
    frame at the zero pose* (origin at the machine's tool point, the base frame's axes) moved by
    the tool-chain joints up to and including the named one; for a URDF link name it is that
    link's own URDF frame. ``rotation`` and ``translation`` are required.
    """

    effector: str | None
    R: np.ndarray
    t: np.ndarray
    rule: str | None = None
    link: str | None = None

    def to_dict(self) -> dict:
        where = {"link": self.link} if self.link is not None else {"effector": self.effector}
        if self.rule:
            return {**where, "rule": self.rule}
        return {**where, "rotation": [[float(v) for v in r] for r in self.R],
                "translation": [float(v) for v in self.t]}

    def __repr__(self) -> str:
        where = f"link={self.link!r}" if self.link is not None else f"effector={self.effector!r}"
        if self.rule:
            return f"Mounting({where}, rule={self.rule!r})"
        return f"Mounting({where}, t=[{', '.join(f'{v:.4g}' for v in self.t)}] mm)"


def _rotation_taking(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The minimal rotation taking unit vector a to unit vector b (scipy's align_vectors)."""
    from scipy.spatial.transform import Rotation

    rot, _ = Rotation.align_vectors(np.atleast_2d(b), np.atleast_2d(a))
    return rot.as_matrix()


@dataclass(frozen=True, eq=False)
class Rig:
    """A validated rangefinder rig (mm, radians)."""

    name: str
    beams: tuple[Beam, ...]
    datum_plane: np.ndarray | None = None
    reading_sigma: float | None = None
    source: str | None = None
    notes: Mapping[str, Any] = field(default_factory=dict, compare=False)
    mounting: Mounting | None = None

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(b.name for b in self.beams)

    @property
    def origins(self) -> np.ndarray:
        """(N, 3) beam origins, mm."""
        return _frozen(np.array([b.origin for b in self.beams]))

    @property
    def directions(self) -> np.ndarray:
        """(N, 3) unit beam directions (origin toward the surface)."""
        return _frozen(np.array([b.direction for b in self.beams]))

    @property
    def covariances(self) -> np.ndarray | None:
        """(N, 5, 5) calibration covariances (mm, rad) or ``None`` if any beam lacks one."""
        if any(b.covariance is None for b in self.beams):
            return None
        return _frozen(np.array([b.covariance for b in self.beams]))

    @property
    def bases(self) -> np.ndarray | None:
        """(N, 2, 3) direction bases of the covariances, or ``None``."""
        if any(b.basis is None for b in self.beams):
            return None
        return _frozen(np.array([b.basis for b in self.beams]))

    def __len__(self) -> int:
        return len(self.beams)

    def __repr__(self) -> str:
        sig = "" if self.reading_sigma is None else f", reading_sigma {self.reading_sigma:g} mm"
        cal = ", calibrated (covariances)" if self.covariances is not None else ""
        mnt = "" if self.mounting is None else f", {self.mounting!r}"
        return f"Rig({self.name!r}: {len(self.beams)} beams {', '.join(self.names)}{sig}{cal}{mnt})"

    def with_geometry(self, origins: np.ndarray, directions: np.ndarray, *,
                      name: str | None = None, **changes: Any) -> "Rig":
        """A copy with new origins/directions (covariances dropped) and other fields changed."""
        beams = tuple(Beam(b.name, _frozen(o), _frozen(np.asarray(u) / np.linalg.norm(u)))
                      for b, o, u in zip(self.beams, np.asarray(origins, float),
                                         np.asarray(directions, float)))
        return replace(self, beams=beams, name=name or self.name, **changes)

    def with_covariances(self, covariances, bases) -> "Rig":
        """A copy whose beams carry calibration covariances (N, 5, 5; mm, rad) with the direction
        bases (N, 2, 3) they refer to, as a calibration reports them."""
        beams = tuple(replace(b, covariance=c, basis=e)
                      for b, c, e in zip(self.beams, covariances, bases))
        return replace(self, beams=beams)

    def to_dict(self) -> dict:
        """The description as in the YAML file (mm, degrees)."""
        d: dict[str, Any] = {"name": self.name}
        d.update({k: v for k, v in self.notes.items() if k not in ("name", "beams")})
        if self.datum_plane is not None:
            d["datum_plane"] = [float(v) for v in self.datum_plane]
        if self.reading_sigma is not None:
            d["reading_sigma"] = float(self.reading_sigma)
        if self.mounting is not None:
            d["mounting"] = self.mounting.to_dict()
        beams = []
        for b in self.beams:
            e: dict[str, Any] = {"name": b.name, "origin": [float(v) for v in b.origin],
                                 "direction": [float(v) for v in b.direction]}
            if b.covariance is not None:
                e["direction_basis"] = [[float(v) for v in row] for row in b.basis]
                c = b.covariance * np.outer(_TO_FILE, _TO_FILE)
                e["covariance"] = [[float(v) for v in row] for row in c]
            beams.append(e)
        d["beams"] = beams
        return d

    def to_yaml(self, header: str | None = None) -> str:
        """YAML text of :meth:`to_dict` (full float precision), with an optional comment header."""
        text = yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None, width=100)
        if header:
            text = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines()) + text
        return text

    def dump(self, path: Path | str, header: str | None = None) -> Path:
        """Write :meth:`to_yaml` atomically (:func:`drillrivet.io.files.write_atomic`: temp file in
        the same directory, then rename; an unwritable place is an ``InputFileError``)."""
        from drillrivet.io.files import write_atomic

        text = self.to_yaml(header)
        write_atomic(str(path), lambda fh: fh.write(text))
        return Path(path)


_number = number


def _vector(value: Any, n: int, fld: str, src: str | None) -> np.ndarray:
    return vector(value, n, fld, src)


def _unit(value: Any, fld: str, src: str | None) -> np.ndarray:
    return unit_vector(value, 3, fld, src, UNIT_TOL)


def _beam(spec: Any, i: int, src: str | None) -> Beam:
    f = f"beams[{i}]"
    if not isinstance(spec, Mapping):
        raise DescriptionError(f, "expected a mapping with name, origin, direction", src)
    unknown = set(spec) - {"name", "origin", "direction", "covariance", "direction_basis"}
    if unknown:
        raise DescriptionError(f"{f}.{sorted(unknown)[0]}", "unknown entry", src)
    name = spec.get("name")
    if not isinstance(name, str) or not name.strip():
        raise DescriptionError(f"{f}.name", f"expected a non-empty string, got {name!r}", src)
    f = f"beams.{name}"
    for key in ("origin", "direction"):
        if key not in spec:
            raise DescriptionError(f"{f}.{key}", "missing", src)
    origin = _vector(spec["origin"], 3, f"{f}.origin", src)
    direction = _unit(spec["direction"], f"{f}.direction", src)
    cov = basis = None
    if ("covariance" in spec) != ("direction_basis" in spec):
        raise DescriptionError(f"{f}.covariance", "covariance and direction_basis go together", src)
    if "covariance" in spec:
        rows = spec["direction_basis"]
        if not isinstance(rows, (list, tuple)) or len(rows) != 2:
            raise DescriptionError(f"{f}.direction_basis", "expected 2 unit vectors", src)
        basis = np.array([_unit(r, f"{f}.direction_basis[{k}]", src) for k, r in enumerate(rows)])
        gram = np.vstack([basis, direction]) @ np.vstack([basis, direction]).T
        if np.max(np.abs(gram - np.eye(3))) > 1e-8:
            raise DescriptionError(f"{f}.direction_basis",
                                   "must be orthonormal and orthogonal to the direction", src)
        c = spec["covariance"]
        if not isinstance(c, (list, tuple)) or len(c) != 5:
            raise DescriptionError(f"{f}.covariance", "expected a 5x5 matrix (mm, deg)", src)
        c = np.array([_vector(r, 5, f"{f}.covariance[{k}]", src) for k, r in enumerate(c)])
        if np.max(np.abs(c - c.T)) > 1e-9 * max(1.0, np.max(np.abs(c))):
            raise DescriptionError(f"{f}.covariance", "not symmetric", src)
        if np.min(np.linalg.eigvalsh(c)) < -1e-12 * max(1.0, np.max(np.abs(c))):
            raise DescriptionError(f"{f}.covariance", "not positive semidefinite", src)
        cov = c / np.outer(_TO_FILE, _TO_FILE)
    return Beam(name, _frozen(origin), _frozen(direction),
                None if cov is None else _frozen(cov), None if basis is None else _frozen(basis))


def rig_from_dict(d: Any, source: str | None = None) -> Rig:
    """Validate a parsed rig description (mapping as in the YAML file) into a :class:`Rig`.

    >>> r = rig_from_dict({"name": "t", "beams": [
    ...     {"name": "a", "origin": [0, 0, 0], "direction": [0, 0, -1]}]})
    >>> r.directions.tolist()
    [[0.0, 0.0, -1.0]]
    """
    src = source
    name = named_root(d, src)
    beams_raw = d.get("beams")
    if not isinstance(beams_raw, (list, tuple)) or not beams_raw:
        raise DescriptionError("beams", "expected a non-empty list of beams", src)
    beams = tuple(_beam(b, i, src) for i, b in enumerate(beams_raw))
    seen: set[str] = set()
    for b in beams:
        if b.name in seen:
            raise DescriptionError(f"beams.{b.name}", "duplicate beam name", src)
        seen.add(b.name)
    plane = None
    if d.get("datum_plane") is not None:
        plane = _vector(d["datum_plane"], 4, "datum_plane", src)
        norm = float(np.linalg.norm(plane[:3]))
        if abs(norm - 1.0) > UNIT_TOL:
            raise DescriptionError("datum_plane", f"[a, b, c] must be a unit normal, norm is "
                                   f"{norm:.12g}", src)
    sigma = None
    if d.get("reading_sigma") is not None:
        sigma = _number(d["reading_sigma"], "reading_sigma", src, positive=True)
    mounting = _mounting(d.get("mounting"), plane, src) if d.get("mounting") is not None else None
    notes = {k: v for k, v in d.items()
             if k not in ("name", "beams", "datum_plane", "reading_sigma", "mounting")}
    return Rig(name, beams, None if plane is None else _frozen(plane), sigma, src, notes, mounting)


def _mounting(spec: Any, plane: np.ndarray | None, src: str | None) -> Mounting:
    if not isinstance(spec, Mapping):
        raise DescriptionError("mounting", "expected a mapping", src)
    unknown = set(spec) - {"effector", "link", "rule", "rotation", "translation"}
    if unknown:
        raise DescriptionError(f"mounting.{sorted(unknown)[0]}", "unknown entry (known: effector "
                               "or link, rule or rotation and translation)", src)
    link = spec.get("link")
    effector = spec.get("effector")
    if link is not None:
        if effector is not None:
            raise DescriptionError("mounting.link", "give either effector (seed 000's 'upper') or "
                                   "link, not both", src)
        if not isinstance(link, str) or not link.isidentifier():
            raise DescriptionError("mounting.link", f"expected a joint or link name of the tool "
                                   f"chain, or 'tool', got {link!r}", src)
        if spec.get("rule") is not None:
            raise DescriptionError("mounting.rule", "a rule goes with effector: upper; a link "
                                   "mounting gives rotation and translation", src)
    elif effector != "upper":
        raise DescriptionError("mounting.effector", f"expected 'upper' (the drilling effector) or "
                               f"a link: NAME of the tool chain, got {effector!r}", src)
    rule = spec.get("rule")
    if rule is not None:
        if rule not in MOUNTING_RULES:
            raise DescriptionError("mounting.rule", f"expected one of {MOUNTING_RULES}, got {rule!r}", src)
        if plane is None:
            raise DescriptionError("mounting.rule", f"rule {rule!r} needs a datum_plane", src)
        R = _rotation_taking(plane[:3], np.array([0.0, 0.0, 1.0]))
        t = -plane[3] * np.array([0.0, 0.0, 1.0])
        return Mounting("upper", _frozen(R), _frozen(t), rule)
    R = spec.get("rotation")
    if not isinstance(R, (list, tuple)) or len(R) != 3:
        raise DescriptionError("mounting.rotation", "expected 3 rows of 3 numbers (or a rule)", src)
    R = np.array([_vector(r, 3, f"mounting.rotation[{i}]", src) for i, r in enumerate(R)])
    if np.max(np.abs(R @ R.T - np.eye(3))) > 1e-9 or np.linalg.det(R) < 0:
        raise DescriptionError("mounting.rotation", "is not a rotation matrix (orthonormal, det +1)", src)
    t = _vector(spec.get("translation"), 3, "mounting.translation", src)
    if link is not None:
        return Mounting(None, _frozen(R), _frozen(t), None, link)
    return Mounting("upper", _frozen(R), _frozen(t))


def rig_from_arrays(origins: Sequence, directions: Sequence, names: Sequence[str] | None = None,
                    name: str = "rig", **kw: Any) -> Rig:
    """A :class:`Rig` from (N, 3) arrays (validated like a file; names default to L1..LN)."""
    o = np.asarray(origins, float)
    u = np.asarray(directions, float)
    if o.ndim != 2 or o.shape[1] != 3 or u.shape != o.shape:
        raise DescriptionError("beams", f"expected two (N, 3) arrays, got {o.shape} and {u.shape}")
    names = list(names) if names is not None else [f"L{i + 1}" for i in range(len(o))]
    if len(names) != len(o):
        raise DescriptionError("beams", f"{len(names)} names for {len(o)} beams")
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    d = {"name": name, "beams": [{"name": str(n), "origin": a.tolist(), "direction": b.tolist()}
                                 for n, a, b in zip(names, o, u)]}
    d.update({k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in kw.items()})
    return rig_from_dict(d, source="<arrays>")


def load_rig(path: Path | str | None = None) -> Rig:
    """Load a rig description; ``None`` gives the embedded rig of seed 001's example."""
    data, src = read_yaml(path, DEFAULT_RIG)
    return rig_from_dict(data, source=src)
