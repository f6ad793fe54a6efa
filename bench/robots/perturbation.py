"""Plant-parameter perturbations: a plant whose physical parameters differ from the nominal
model that the controller keeps.

The keys ``plant.*`` (:class:`PlantParams`, owner ``plant``, read by every run) scale the
plant's physical parameters; the controller's initial estimates (``theta0_fraction`` times
the nominal θ), the §3.3/§5.3 designs from :math:`H(q_0)` and the Kalman observer's model stay
nominal. Every key is optional; unset (``null``) is the plant as modelled:

- ``mass``: per moving body, body mass **and** rotational inertia (same geometry, other
  density);
- ``inertia``: per body, rotational inertia only (about the centre of mass);
- ``friction``: per frictional DOF, Coulomb friction (``frictionloss`` of a joint or tendon);
- ``damping``: per damped DOF, viscous damping (``damping`` of a joint or tendon);
- ``stiffness``: per spring, stiffness (joint or tendon ``stiffness``);
- ``armature``: per DOF, rotor inertia (``armature``);
- ``payload``: an extra point mass [kg] on the end-effector body.

A scale is one number (for every entry) or one per entry. The entries are the robot's: its
:meth:`~bench.robots.base.Robot.plant_layout` (a :class:`PlantLayout`) lists them in a
documented order, each as the MuJoCo elements it scales (:class:`Term`), and says why a key
does nothing for it (such a key is refused). A term either scales a value or, with ``part``,
scales only that part of it (``value + (s − 1)·part``: e.g. the XY-table's tendon armature
:math:`J_1 + m_1 r_x^2` carries both a rotor inertia and a slide mass).

The scaling is an edit of the compiled model through :class:`mujoco.MjSpec`
(:class:`PlantEdit`, hashable: plants of equal settings share the compiled model,
:func:`~bench.sim.models.shared_model`), so MuJoCo derives everything else from the edited
values; with nothing perturbed there is no edit, and the plant is bit for bit the nominal one.
The true θ of the perturbed plant (the values an adaptive law should converge to) is
:mod:`bench.robots.perturbed_theta`'s.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import mujoco
import numpy as np

from bench.errors import ConfigError, OutOfRangeError
from benchcore.params import Params, param

Array = np.ndarray

#: the scale keys, and the MjSpec attribute that each one's terms act on
SCALES = {"mass": "mass", "inertia": "inertia", "friction": "frictionloss",
          "damping": "damping", "stiffness": "stiffness", "armature": "armature"}
#: every key of the owner ``plant``
KEYS = (*SCALES, "payload")
#: range of a scale (a zero or negative scale is no plant)
SCALE_LO, SCALE_HI = 1e-3, 1e3
#: largest payload [kg]
PAYLOAD_HI = 100.0
#: name of the body the payload edit adds
PAYLOAD_BODY = "plant_payload"


@dataclass(frozen=True)
class PlantParams(Params):
    """The plant's parameters (``plant.mass`` ...): scales of the nominal values, a payload.

    ``None`` is the nominal plant; the run's configuration holds the full nominal lists
    (``[1.0, ...]``, payload ``0.0``) of the keys that apply to its robot
    (:func:`complete`). List lengths are the robot's (:class:`PlantLayout`).
    """

    owner: ClassVar[str] = "plant"
    mass: Any = param(None, unit="1", lo=SCALE_LO, hi=SCALE_HI, shape="axis",
                      doc="scale of body mass and rotational inertia, per moving body")
    inertia: Any = param(None, unit="1", lo=SCALE_LO, hi=SCALE_HI, shape="axis",
                         doc="scale of rotational inertia only, per body")
    friction: Any = param(None, unit="1", lo=SCALE_LO, hi=SCALE_HI, shape="axis",
                          doc="scale of Coulomb friction (frictionloss), per frictional DOF")
    damping: Any = param(None, unit="1", lo=SCALE_LO, hi=SCALE_HI, shape="axis",
                         doc="scale of viscous damping, per damped DOF")
    stiffness: Any = param(None, unit="1", lo=SCALE_LO, hi=SCALE_HI, shape="axis",
                           doc="scale of spring stiffness, per spring")
    armature: Any = param(None, unit="1", lo=SCALE_LO, hi=SCALE_HI, shape="axis",
                          doc="scale of rotor inertia (armature), per DOF")
    payload: Any = param(None, unit="kg", lo=0.0, hi=PAYLOAD_HI,
                         doc="point mass on the end-effector body (0: none)")


# =================================================================================================
# the robot's layout
# =================================================================================================
@dataclass(frozen=True)
class Term:
    """One MuJoCo value an entry scales.

    Attributes:
        kind: ``"body"``, ``"joint"`` or ``"tendon"``.
        name: the element's name.
        attr: ``"mass"`` (body mass and inertia), ``"inertia"``, ``"frictionloss"``,
            ``"damping"``, ``"stiffness"`` or ``"armature"``.
        part: ``None``: the whole value scales; else only this part of it (joints, tendons).
    """

    kind: str
    name: str
    attr: str
    part: float | None = None


@dataclass(frozen=True)
class Entry:
    """One entry of a scale key: its label (for messages and docs) and its terms."""

    label: str
    terms: tuple[Term, ...]


@dataclass(frozen=True)
class PlantLayout:
    """What the ``plant.*`` keys act on for one robot (variant, configuration).

    Attributes:
        entries: scale key -> its entries in the documented order (a key absent: refused).
        payload_body: the body the payload is fixed to ("" : ``payload`` refused).
        payload_pos: the payload's position in that body [m].
        reasons: key -> why it does nothing for this robot (for the refusal).
    """

    entries: Mapping[str, tuple[Entry, ...]] = field(default_factory=dict)
    payload_body: str = ""
    payload_pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    reasons: Mapping[str, str] = field(default_factory=dict)

    def applies(self, key: str) -> bool:
        """Whether ``plant.<key>`` does something for this robot."""
        return bool(self.payload_body) if key == "payload" else bool(self.entries.get(key))

    def labels(self, key: str) -> tuple[str, ...]:
        """The entries' labels of a scale key."""
        return tuple(e.label for e in self.entries.get(key, ()))

    def why(self, key: str) -> str:
        """Why a key does nothing (for messages)."""
        return self.reasons.get(key, "this robot has nothing it scales")


def bodies(names: tuple[str, ...], attr: str) -> tuple[Entry, ...]:
    """One entry per body, each scaling the body's ``attr`` (``"mass"`` or ``"inertia"``)."""
    return tuple(Entry(b, (Term("body", b, attr),)) for b in names)


def elements(kind: str, names: tuple[str, ...], attr: str,
             labels: tuple[str, ...] | None = None) -> tuple[Entry, ...]:
    """One entry per joint or tendon, each scaling its ``attr`` as a whole."""
    return tuple(Entry(lab, (Term(kind, n, attr),))
                 for n, lab in zip(names, labels or names, strict=True))


# =================================================================================================
# the resolved perturbation
# =================================================================================================
@dataclass(frozen=True)
class PlantScales:
    """The scales of one run (key -> one per entry) and the payload [kg]."""

    values: tuple[tuple[str, tuple[float, ...]], ...] = ()
    payload: float = 0.0

    def scale(self, key: str, n: int) -> Array:
        """The scales of ``key`` (ones when it is nominal or does not apply)."""
        v = dict(self.values).get(key)
        return np.ones(n) if v is None else np.array(v, dtype=float)

    @property
    def nominal(self) -> bool:
        """Whether the plant is the nominal one."""
        return self.payload == 0.0 and all(x == 1.0 for _, v in self.values for x in v)


NOMINAL = PlantScales()


def _entries(layout: PlantLayout, key: str, value: Any) -> tuple[float, ...]:
    """One scale per entry of ``key`` (a scalar broadcasts)."""
    labels = layout.labels(key)
    if isinstance(value, list | tuple):
        if len(value) != len(labels):
            raise OutOfRangeError(f"plant.{key}", list(value),
                                  f"a scalar or a list of {len(labels)} values (one per entry: "
                                  f"{', '.join(labels)})")
        return tuple(float(x) for x in value)
    return (float(value),) * len(labels)


def scales_of(layout: PlantLayout, values: Mapping[str, Any], where: str) -> PlantScales:
    """The perturbation that the ``plant.*`` keys ``values`` (without the prefix; checked by
    :class:`PlantParams`) ask of a robot with ``layout``.

    Raises:
        ConfigError: a key that does nothing for the robot is set (naming why), a list of the
            wrong length (naming the entries).
    """
    out: list[tuple[str, tuple[float, ...]]] = []
    payload = 0.0
    for key, v in values.items():
        if v is None:
            continue
        if key not in KEYS:
            continue  # PlantParams refuses unknown keys
        if not layout.applies(key):
            if key == "payload" and v == 0.0:
                continue
            raise ConfigError(f"plant.{key} does nothing for {where}: {layout.why(key)}")
        if key == "payload":
            payload = float(v)
        else:
            out.append((key, _entries(layout, key, v)))
    return PlantScales(tuple(out), payload)


def complete(layout: PlantLayout, scales: PlantScales) -> dict[str, Any]:
    """The ``plant.*`` keys of a resolved configuration: every key that applies, with its full
    list (nominal ``[1.0, ...]``) or payload, so that a relative perturbation finds a numeric
    nominal value for each entry; the keys that do nothing are left out."""
    out: dict[str, Any] = {}
    for key in SCALES:
        if layout.applies(key):
            n = len(layout.labels(key))
            out[f"plant.{key}"] = [float(x) for x in scales.scale(key, n)]
    if layout.applies("payload"):
        out["plant.payload"] = float(scales.payload)
    return out


# =================================================================================================
# the edit of the compiled model
# =================================================================================================
def _balanced(inertia: Array) -> Array:
    """Principal moments scaled: an inertia at the edge of the triangle inequality (the
    PUMA's link 3, ``mjcf/puma560/README.md``) may leave it by rounding after the product;
    the largest moment is then set to the sum of the others (a change of one rounding unit),
    which MuJoCo's compiler accepts."""
    k = int(np.argmax(inertia))
    a, b = (float(x) for x in np.delete(inertia, k))
    rest = a + b
    if inertia[k] > rest:
        inertia[k] = rest
    return inertia


def _times(x: Any, s: float) -> Any:
    return np.asarray(x, dtype=float) * s if np.ndim(x) else float(x) * s


def _plus(x: Any, d: float) -> Any:
    if np.ndim(x):
        a = np.array(x, dtype=float)
        a[0] += d
        return a
    return float(x) + d


@dataclass(frozen=True)
class PlantEdit:
    """The edit of a scene for one perturbation (hashable, see the module docstring).

    Attributes:
        terms: ``(term, scale)`` pairs, applied in order.
        payload: point mass added on ``payload_body`` at ``payload_pos`` [kg, m].
    """

    terms: tuple[tuple[Term, float], ...] = ()
    payload: float = 0.0
    payload_body: str = ""
    payload_pos: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __call__(self, spec: mujoco.MjSpec) -> None:
        for t, s in self.terms:
            el = getattr(spec, t.kind)(t.name)
            if el is None:
                raise ConfigError(f"plant: the scene has no {t.kind} '{t.name}'")
            if t.kind == "body":
                if t.attr == "mass":
                    el.mass = float(el.mass) * s
                full = np.asarray(el.fullinertia, dtype=float)
                if np.isfinite(full[0]):
                    el.fullinertia = full * s
                else:
                    el.inertia = _balanced(np.asarray(el.inertia, dtype=float) * s)
                continue
            old = getattr(el, t.attr)
            new = _times(old, s) if t.part is None else _plus(old, (s - 1.0) * t.part)
            setattr(el, t.attr, new)
        if self.payload > 0.0:
            b = spec.body(self.payload_body).add_body()
            b.name, b.pos = PAYLOAD_BODY, list(self.payload_pos)
            b.mass, b.inertia, b.explicitinertial = self.payload, [0.0, 0.0, 0.0], True
            b.ipos, b.iquat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]


def plant_edit(layout: PlantLayout, scales: PlantScales,
               payload: bool = True) -> PlantEdit | None:
    """The edit of a perturbation (``None``: nothing changes; ``payload=False``: the
    robot adds the payload itself)."""
    terms = []
    for key, v in scales.values:
        for e, s in zip(layout.entries.get(key, ()), v, strict=True):
            if s != 1.0:
                terms += [(t, s) for t in e.terms]
    m = scales.payload if payload else 0.0
    if not terms and m == 0.0:
        return None
    return PlantEdit(tuple(terms), m, layout.payload_body, layout.payload_pos)


@dataclass(frozen=True)
class Chain:
    """Scene edits applied one after the other (hashable when each is)."""

    edits: tuple[Callable[[mujoco.MjSpec], None], ...]

    def __call__(self, spec: mujoco.MjSpec) -> None:
        for e in self.edits:
            e(spec)


def chain(*edits: Callable[[mujoco.MjSpec], None] | None
          ) -> Callable[[mujoco.MjSpec], None] | None:
    """The edits that are not ``None``, one after the other (``None`` when there is none)."""
    live = tuple(e for e in edits if e is not None)
    if not live:
        return None
    return live[0] if len(live) == 1 else Chain(live)
