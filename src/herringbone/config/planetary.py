"""The record of one planetary stage: sun, ring, carrier, N planets, their meshes and supports (SI).

A stage is the data of the lumped-parameter model of Lin and Parker (1999), "Analytical
characterization of the unique properties of planetary gear free vibration", J. Vib. Acoust.
121:316-321: three central members (carrier, ring, sun) with two translations and one rotation
each, N planets on the carrier at the angles ``psi_n``, sun-planet and ring-planet meshes as
linear springs along their lines of action, planet bearings as isotropic springs between planet
and carrier, and supports of the central members (translational and torsional; each free,
a spring, or grounded).

Every dimensional field carries its unit in its name. :func:`parse_stage` validates a nested dict
and raises :class:`~herringbone.errors.ConfigError` whose lines name the field, its value and the
valid range; the geometric conditions (assembly, ring larger than sun, planets that overlap,
planets at the same angle) are checked here too and name the elements concerned.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..errors import ConfigError
from .rolling_bearing import BallBearingFields, RollerBearingFields
from .validation import validation_messages

__all__ = ["Support", "CentralMember", "PlanetSet", "PlanetBallBearing", "PlanetRollerBearing", "TrainPlanetSet",
           "StageMeshes", "ToothNumbers", "PlanetaryStage",
           "parse_stage", "PlanetarySpec", "CENTRAL", "FREE", "GROUNDED"]

#: The central members in the order of the DOF table (Lin and Parker's order).
CENTRAL = ("carrier", "ring", "sun")
FREE = "free"
GROUNDED = "grounded"


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


def _stiffness(value, unit: str) -> float:
    """``"free"`` -> 0, ``"grounded"`` -> inf, a number >= 0 (finite) -> itself."""
    if value == FREE:
        return 0.0
    if value == GROUNDED:
        return math.inf
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (0.0 <= float(value) < math.inf):
        raise ValueError(f"{value!r} is not a stiffness: give a finite number >= 0 [{unit}], "
                         f"'{FREE}' or '{GROUNDED}'")
    return float(value)


class Support(_Spec):
    """Support of a central member to the housing: isotropic translational and torsional springs.

    Each is ``"free"`` (0), a stiffness, or ``"grounded"`` (the DOFs are removed from the model).
    """

    translational_N_per_m: float | Literal["free", "grounded"] = Field(
        FREE, description="isotropic lateral stiffness [N/m], 'free' or 'grounded'")
    torsional_Nm_per_rad: float | Literal["free", "grounded"] = Field(
        FREE, description="torsional stiffness [N m/rad], 'free' or 'grounded'")
    axial_N_per_m: float | Literal["free", "grounded"] = Field(
        FREE, description="axial stiffness [N/m], 'free' or 'grounded' (a train's herringbone stage only; "
                          "the planar model has no axial DOFs)")

    @field_validator("translational_N_per_m", mode="wrap")
    @classmethod
    def _kt(cls, v, handler):
        _stiffness(v, "N/m")
        return handler(v)

    @field_validator("torsional_Nm_per_rad", mode="wrap")
    @classmethod
    def _kr(cls, v, handler):
        _stiffness(v, "N m/rad")
        return handler(v)

    @field_validator("axial_N_per_m", mode="wrap")
    @classmethod
    def _ka(cls, v, handler):
        _stiffness(v, "N/m")
        return handler(v)

    @property
    def k_axial(self) -> float:
        """[N/m]; 0 free, inf grounded."""
        return _stiffness(self.axial_N_per_m, "N/m")

    @property
    def k_translational(self) -> float:
        """[N/m]; 0 free, inf grounded."""
        return _stiffness(self.translational_N_per_m, "N/m")

    @property
    def k_torsional(self) -> float:
        """[N m/rad]; 0 free, inf grounded."""
        return _stiffness(self.torsional_Nm_per_rad, "N m/rad")


class CentralMember(_Spec):
    """Sun, ring or carrier: mass, polar inertia, the radius of its rotation coordinate u = r theta.

    For sun and ring ``base_radius_m`` is the base radius; for the carrier it is the radius of the
    circle of planet centres (Lin and Parker's carrier "base radius").
    """

    mass_kg: float = Field(gt=0.0, le=1.0e6)
    inertia_kg_m2: float = Field(gt=0.0, le=1.0e6, description="polar inertia [kg m^2]")
    base_radius_m: float = Field(gt=0.0, le=50.0)
    support: Support = Field(default_factory=Support)

    @property
    def equivalent_mass_kg(self) -> float:
        """I / r^2 [kg], the mass of the coordinate u = r theta."""
        return self.inertia_kg_m2 / self.base_radius_m ** 2


class PlanetSet(_Spec):
    """N identical planets on the carrier at the angles ``angles_deg`` (from the carrier's x axis, counter-clockwise)."""

    angles_deg: list[float] = Field(min_length=1, max_length=32)
    mass_kg: float = Field(gt=0.0, le=1.0e6)
    inertia_kg_m2: float = Field(gt=0.0, le=1.0e6, description="polar inertia of one planet [kg m^2]")
    base_radius_m: float = Field(gt=0.0, le=50.0)
    tip_radius_m: float | None = Field(None, gt=0.0, le=50.0,
                                       description="tip radius for the overlap check; omit to check with the base radius")
    bearing_N_per_m: float = Field(gt=0.0, le=1.0e13, description="isotropic planet bearing stiffness [N/m]")
    bearing_axial_N_per_m: float = Field(
        0.0, ge=0.0, le=1.0e13, description="axial planet bearing stiffness [N/m] (a train's herringbone stage "
                                            "only; 0: the planets float axially, located by their two helices)")

    @field_validator("angles_deg")
    @classmethod
    def _angles(cls, v):
        bad = [a for a in v if not (0.0 <= a < 360.0)]
        if bad:
            raise ValueError(f"angles {bad} outside [0, 360) degrees")
        return v

    @property
    def count(self) -> int:
        return len(self.angles_deg)

    @property
    def equivalent_mass_kg(self) -> float:
        return self.inertia_kg_m2 / self.base_radius_m ** 2


_PLANET_DAMPING = "c = 2 xi m_planet omega_n on the planet's velocity relative to its pin (omega_n the train's)"


class PlanetBallBearing(BallBearingFields):
    """A planet bearing that is a ball bearing: the fields of a train's ``[[ball_bearings]]`` (ranges and
    defaults of :class:`~herringbone.config.rolling_bearing.BallBearingFields`) with ``kind = "ball"``; its
    pin is the inner ring, fixed in the carrier, the planet the outer ring."""

    kind: Literal["ball"]
    damping_ratio: float = Field(0.0, ge=0.0, le=5.0, description=_PLANET_DAMPING)

    @property
    def element_diameter_mm(self) -> float:
        return self.ball_diameter_mm


class PlanetRollerBearing(RollerBearingFields):
    """A planet bearing that is a cylindrical roller bearing: the fields of a train's ``[[roller_bearings]]``
    with ``kind = "roller"`` (pin the inner ring, planet the outer ring)."""

    kind: Literal["roller"]
    damping_ratio: float = Field(0.0, ge=0.0, le=5.0, description=_PLANET_DAMPING)

    @property
    def element_diameter_mm(self) -> float:
        return self.roller_diameter_mm


class TrainPlanetSet(PlanetSet):
    """The planets of a train's stage: those of :class:`PlanetSet`, their bearings either linear springs
    (``bearing_N_per_m``, the default kind) or rolling-element bearings (``bearing``, a table with
    ``kind = "ball"`` or ``"roller"``; the family :mod:`herringbone.model.elements.planet_rolling`), not both.
    With ``bearing`` the stage has no linear planet bearing stiffness: Lin and Parker's linear model
    (:mod:`herringbone.model.planetary`: ``natural_modes``, ``static_load_sharing``) needs ``bearing_N_per_m``;
    the train's modes are those of its tangent at the static equilibrium."""

    bearing_N_per_m: float | None = Field(
        None, gt=0.0, le=1.0e13, description="isotropic linear planet bearing stiffness [N/m]; or give bearing")
    bearing: Annotated[PlanetBallBearing | PlanetRollerBearing, Field(discriminator="kind")] | None = Field(
        None, description="a rolling-element planet bearing { kind = 'ball' | 'roller', ... }; or give bearing_N_per_m")

    @model_validator(mode="after")
    def _one_bearing(self):
        if (self.bearing_N_per_m is None) == (self.bearing is None):
            raise ValueError("give exactly one of bearing_N_per_m (linear springs) and bearing (a ball or "
                             f"roller bearing table); got bearing_N_per_m = {self.bearing_N_per_m} and bearing = "
                             f"{'a table' if self.bearing is not None else None}")
        b = self.bearing
        if b is not None:
            outer = b.pitch_diameter_mm + b.element_diameter_mm
            if outer >= 2e3 * self.base_radius_m:
                raise ValueError(
                    f"bearing: pitch_diameter_mm + {b.kind}_diameter_mm = {b.pitch_diameter_mm} + "
                    f"{b.element_diameter_mm} = {outer:.6g} mm must be below the planet's base diameter "
                    f"2 base_radius_m = {2e3 * self.base_radius_m:.6g} mm (the bearing sits inside the planet)")
        return self


class StageMeshes(_Spec):
    """Mean mesh stiffnesses (the same for every planet) and operating pressure angles."""

    sun_planet_N_per_m: float = Field(gt=0.0, le=1.0e13)
    ring_planet_N_per_m: float = Field(gt=0.0, le=1.0e13)
    sun_pressure_angle_deg: float = Field(gt=5.0, lt=45.0)
    ring_pressure_angle_deg: float = Field(gt=5.0, lt=45.0)


class ToothNumbers(_Spec):
    """Tooth numbers of sun, ring (internal) and planets."""

    sun: int = Field(ge=5, le=1000)
    ring: int = Field(ge=10, le=3000)
    planet: int = Field(ge=5, le=1000)


class PlanetaryStage(_Spec):
    """One planetary stage (Lin and Parker 1999's model), SI, validated.

    Attributes
    ----------
    sun, ring, carrier : CentralMember
    planets : PlanetSet
    meshes : StageMeshes
    teeth : ToothNumbers or None
        Needed for the mesh phases and the assembly check; the free vibration does not use them.
    """

    name: str = "planetary"
    sun: CentralMember
    ring: CentralMember
    carrier: CentralMember
    planets: PlanetSet
    meshes: StageMeshes
    teeth: ToothNumbers | None = None

    @model_validator(mode="after")
    def _geometry(self):
        problems = []
        n = self.planets.count
        psi = sorted(self.planets.angles_deg)
        if self.ring.base_radius_m <= self.sun.base_radius_m:
            problems.append(f"ring.base_radius_m = {self.ring.base_radius_m} must exceed sun.base_radius_m = "
                            f"{self.sun.base_radius_m} (a ring smaller than the sun)")
        if n > 1:
            r_tip = self.planets.tip_radius_m or self.planets.base_radius_m
            which = "tip" if self.planets.tip_radius_m else "base"
            for i in range(n):
                a, b = psi[i], psi[(i + 1) % n] + (360.0 if i + 1 == n else 0.0)
                gap = b - a
                if gap < 1e-9:
                    problems.append(f"planets.angles_deg: two planets at {a} degrees")
                    continue
                dist = 2.0 * self.carrier.base_radius_m * math.sin(math.radians(gap) / 2.0)
                if dist <= 2.0 * r_tip:
                    problems.append(
                        f"planets at {a} and {b % 360.0} degrees overlap: centre distance {dist:.6g} m <= twice "
                        f"the planet {which} radius {2.0 * r_tip:.6g} m (carrier.base_radius_m = "
                        f"{self.carrier.base_radius_m})")
        if self.teeth is not None:
            z = self.teeth
            if z.ring <= z.sun:
                problems.append(f"teeth.ring = {z.ring} must exceed teeth.sun = {z.sun}")
            for k, a in enumerate(self.planets.angles_deg):
                m = (z.sun + z.ring) * a / 360.0
                if abs(m - round(m)) > 1e-6:
                    problems.append(
                        f"planet {k + 1} at {a} degrees does not assemble: (teeth.sun + teeth.ring) * psi / 360 = "
                        f"({z.sun} + {z.ring}) * {a} / 360 = {m:.6g} must be an integer")
        if problems:
            raise ValueError("\n".join(problems))
        return self

    # ---- derived quantities -------------------------------------------------------------------
    @property
    def n_planets(self) -> int:
        return self.planets.count

    def member(self, name: str) -> CentralMember:
        return {"carrier": self.carrier, "ring": self.ring, "sun": self.sun}[name]

    @property
    def angles_rad(self) -> np.ndarray:
        """Planet angles psi_n [rad], (N,)."""
        return np.radians(np.asarray(self.planets.angles_deg, dtype=float))

    @property
    def equally_spaced(self) -> bool:
        """True when the planets sit at psi_1 + 2 pi (n - 1) / N (in any order)."""
        n = self.n_planets
        psi = sorted((a - self.planets.angles_deg[0]) % 360.0 for a in self.planets.angles_deg)
        return all(abs(p - 360.0 * k / n) < 1e-9 for k, p in enumerate(psi))




def parse_stage(data: dict, source: str = "planetary stage") -> PlanetaryStage:
    """Validate a stage given as a nested dict; :class:`ConfigError` lists every problem.

    Each line names the field path, its value and the valid range (pydantic's bounds), or the
    geometric condition violated and the elements concerned.
    """
    try:
        return PlanetaryStage.model_validate(data)
    except ValidationError as err:
        raise ConfigError(validation_messages(err), source) from None


class PlanetarySpec(PlanetaryStage):
    """A planetary stage as a section of a train (``[[planetary]]``): the stage record and its mesh dynamics.

    Every field of :class:`PlanetaryStage` (with its validation: ranges, a ring smaller than the sun,
    overlapping planets, the assembly condition), with the tooth numbers required (the mesh phases
    follow from them and the planet angles, :func:`herringbone.model.planetary.phasing.mesh_phases`),
    and the nonlinear and time-dependent terms of every sun-planet and ring-planet mesh: backlash,
    the rectangular stiffness wave about the mean stiffness of ``meshes`` (its contact ratio and the
    step k_double - k_single relative to the mean), mesh damping and a sinusoidal transmission error,
    each mesh shifted by its phase. Element names: the members ``<name>.sun``, ``<name>.ring``,
    ``<name>.carrier``, ``<name>.p1`` ... ``<name>.pN`` (planets in the order of ``planets.angles_deg``).
    """

    name: str = Field(description="unique name; the members are <name>.sun, <name>.ring, <name>.carrier, <name>.p1..")
    teeth: ToothNumbers
    planets: TrainPlanetSet
    kind: Literal["spur", "herringbone"] = Field(
        "spur", description="spur: the planar model (x, y, theta); herringbone: two helices of opposite hand per "
                            "mesh and an axial DOF z on every body")
    base_helix_angle_deg: float = Field(0.0, ge=0.0, lt=45.0, description="beta_b of every helix (herringbone)")
    stagger_mm: float = Field(
        0.0, ge=-2000.0, le=2000.0,
        description="herringbone: axial apex offset of helix 2 against helix 1, the same on every gear; helix 2 of "
                    "every mesh is shifted by stagger tan(beta_b) / p_bt mesh periods (p_bt = 2 pi r_s / Z_s)")
    half_backlash_um: float = Field(0.0, ge=0.0, le=1000.0, description="half backlash of every mesh [um]")
    mesh_damping_ratio: float = Field(0.05, ge=0.0, le=2.0,
                                      description="c = 2 zeta sqrt(k_mean m_e) of every mesh (m_e of its two gears)")
    stiffness_variation: float = Field(
        0.0, ge=0.0, le=10.0, description="(k_double - k_single) / k_mean of the rectangular stiffness wave")
    sun_planet_contact_ratio: float = Field(1.6, gt=1.0, le=3.0, description="transverse contact ratio eps_alpha")
    ring_planet_contact_ratio: float = Field(1.8, gt=1.0, le=3.0, description="transverse contact ratio eps_alpha")
    fourier_order: int = Field(5, ge=0, le=40, description="harmonics of the stiffness wave kept")
    te_amplitude_um: float = Field(0.0, ge=0.0, le=1000.0,
                                   description="sinusoidal transmission error e of every mesh [um], at its mesh phase")
    bearing_damping_ratio: float | None = Field(
        None, ge=0.0, le=2.0, description="planet bearings c = 2 zeta sqrt(k_p m_p); omit for structural_damping_ratio")
    carrier_frame_terms: bool = Field(
        False, description="the carrier frame's gyroscopic and centripetal terms (Lin and Parker's Omega_c G q' and "
                           "-Omega_c^2 K_Omega q) at the carrier's speed; false: the stationary-frame model")
    pin_errors_um: list[tuple[float, float]] | None = Field(
        None, description="per planet, (radial outward, tangential counter-clockwise) position error of its pin "
                          "on the carrier [um], each within [-1000, 1000]; omit for none")

    @model_validator(mode="after")
    def _waves(self):
        problems = []
        if self.kind == "spur" and (self.base_helix_angle_deg != 0.0 or self.stagger_mm != 0.0):
            problems.append(f"kind = 'spur' with base_helix_angle_deg = {self.base_helix_angle_deg} and stagger_mm = "
                            f"{self.stagger_mm}: both must be 0 (give kind = 'herringbone' for helices)")
        if self.kind == "herringbone" and self.base_helix_angle_deg == 0.0:
            problems.append("kind = 'herringbone' needs base_helix_angle_deg > 0 (and < 45)")
        if self.kind == "herringbone" and self.stagger_mm != 0.0:
            z = self.teeth
            pitch = {g: 2.0 * math.pi * r / n for g, r, n in (("sun", self.sun.base_radius_m, z.sun),
                                                              ("ring", self.ring.base_radius_m, z.ring),
                                                              ("planet", self.planets.base_radius_m, z.planet))}
            if max(pitch.values()) > 1.01 * min(pitch.values()):
                problems.append(
                    "stagger_mm = {:g} needs one transverse base pitch 2 pi r_b / Z for sun, ring and planets "
                    "(within 1 %): {}".format(self.stagger_mm, ", ".join(f"{g} {1e3 * v:.5g} mm" for g, v in
                                                                          pitch.items())))
        for which in ("sun_planet", "ring_planet"):
            eps = getattr(self, f"{which}_contact_ratio")
            e = eps - math.floor(eps)
            if self.stiffness_variation * e >= 1.0:
                problems.append(
                    f"stiffness_variation = {self.stiffness_variation} with {which}_contact_ratio = {eps} gives a "
                    f"non-positive single-contact stiffness: stiffness_variation * (eps - floor(eps)) must be < 1")
        if self.planets.bearing is not None and self.bearing_damping_ratio is not None:
            problems.append(f"bearing_damping_ratio = {self.bearing_damping_ratio} is for linear planet bearings "
                            "(planets.bearing_N_per_m); give the rolling planet bearing's "
                            "planets.bearing.damping_ratio")
        if self.pin_errors_um is not None:
            if len(self.pin_errors_um) != self.n_planets:
                problems.append(f"pin_errors_um has {len(self.pin_errors_um)} entries: give (radial, tangential) "
                                f"for each of the {self.n_planets} planets")
            elif any(abs(e) > 1000.0 for pair in self.pin_errors_um for e in pair):
                problems.append(f"pin_errors_um = {self.pin_errors_um}: each must lie in [-1000, 1000] um")
        if problems:
            raise ValueError("\n".join(problems))
        return self

    @property
    def central_members(self) -> dict[str, str]:
        """Member (carrier, ring, sun) -> its element name ``<name>.<member>``."""
        return {m: f"{self.name}.{m}" for m in CENTRAL}

    @property
    def planet_names(self) -> list[str]:
        """``<name>.p1`` ... ``<name>.pN``."""
        return [f"{self.name}.p{k + 1}" for k in range(self.n_planets)]

    @property
    def n_helices(self) -> int:
        """Helices per mesh: 1 (spur), 2 (herringbone)."""
        return 2 if self.kind == "herringbone" else 1

    def member_directions(self, member: str) -> tuple[str, ...]:
        """The DOFs of a central member in the train (x, y, z of a herringbone stage, theta; a grounded support
        removes its DOFs)."""
        sup = self.member(member).support
        out = () if sup.translational_N_per_m == GROUNDED else ("x", "y")
        if self.kind == "herringbone" and sup.axial_N_per_m != GROUNDED:
            out += ("z",)
        return out + (() if sup.torsional_Nm_per_rad == GROUNDED else ("theta",))

    @property
    def planet_directions(self) -> tuple[str, ...]:
        return ("x", "y", "z", "theta") if self.kind == "herringbone" else ("x", "y", "theta")

    def stations(self) -> dict[str, tuple[str, ...]]:
        """Element name -> DOFs of every body of the stage that has some (central members, then planets)."""
        out = {self.central_members[m]: self.member_directions(m) for m in CENTRAL}
        out = {k: v for k, v in out.items() if v}
        out.update({p: self.planet_directions for p in self.planet_names})
        return out
