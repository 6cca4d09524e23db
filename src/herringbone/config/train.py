"""Validated configuration of a gear train assembled from elements (issue 9).

A train is a list of elements in named tables; names, not indices, connect them:

* ``[[shafts]]`` with their ``[[shafts.stations]]`` (nodes with a subset of the DOFs x y z theta,
  a lumped mass and inertia) and optional ``[[shafts.segments]]`` (diameter and length between
  two stations, from which lumped stiffness and mass follow);
* ``[[gears]]`` mounted on stations; ``[[meshes]]`` between gears (``kind = "helical"``: one
  helix; ``"herringbone"``: two helices of opposite hand on the same pair of shafts, with their
  own mesh phases, i.e. a stagger);
* ``[[springs]]`` (linear spring-dampers between two stations or a station and ``"ground"``),
  ``[[couplings]]`` (torsional and lateral springs joining two shafts);
* ``[[ball_bearings]]``, ``[[roller_bearings]]`` and ``[[journal_bearings]]`` on stations;
* ``[[planetary]]``: a planetary stage (:class:`~herringbone.config.planetary.PlanetarySpec`, docs/planetary.md)
  whose bodies ``<stage>.sun``, ``.ring``, ``.carrier``, ``.p1`` ... are stations of their own (x, y, theta
  in the carrier frame); a stage is a whole train, or sits beside shafts joined to them by torsional and
  axial ``[[couplings]]`` to its central members (docs/planetary.md);
* ``[load]`` (input torque on named stations, balancing output torque, fluctuation),
  ``[excitation]``, ``[scaling]``, ``[material]``, and train-wide ``gravity_m_s2``,
  ``structural_damping_ratio``, ``cage``.

Every dimensional field carries its unit in its name. Checks that need only names run here (a
gear on a station that does not exist, a mesh between gears on the same shaft, duplicate names,
a torque path that does not join input and output); the check that every shaft is restrained in
every direction needs the assembled stiffness and runs in :func:`herringbone.model.train.build_train`.
Both raise :class:`~herringbone.errors.ConfigError` with messages that name the elements.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, ValidationInfo, field_validator, model_validator

from ..errors import ConfigError
from .planetary import PlanetarySpec
from .schema import IntegrationConfig
from .validation import validation_messages

__all__ = [
    "StationSpec", "SegmentSpec", "ShaftSpec", "GearSpec", "MeshSpec", "SpringSpec", "CouplingSpec",
    "BallBearingSpec", "RollerBearingSpec", "JournalBearingSpec", "TrainLoad", "TrainExcitation", "TrainScaling",
    "TrainMaterial",
    "TrainConfig", "PRESETS", "load_train", "parse_train",
]

PRESET_DIR = Path(__file__).with_name("presets")
#: Built-in train presets (files in ``config/presets``).
PRESETS = ("paper", "floating-pinion", "single-helical", "two-stage", "planetary-spur", "planetary",
           "planetary-parallel")
GROUND = "ground"


class _Spec(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)


class StationSpec(_Spec):
    """A node of a shaft: its DOFs and lumped mass (gears and segments add theirs)."""

    name: str = Field(description="unique name")
    dofs: Literal["xyzt", "xy", "xyz", "xyt", "t", "z", "zt"] = Field(
        "xyzt", description="its directions: x y lateral, z axial, t rotation")
    mass_kg: float = Field(0.0, ge=0.0, description="lumped mass besides gears and segments [kg]")
    inertia_kg_m2: float = Field(0.0, ge=0.0, description="lumped polar inertia besides gears and segments [kg m^2]")

    @property
    def directions(self) -> tuple[str, ...]:
        return tuple(d for d, c in (("x", "x"), ("y", "y"), ("z", "z"), ("theta", "t")) if c in self.dofs)


class SegmentSpec(_Spec):
    """A uniform solid shaft segment between two stations of its shaft (model/elements/shaft.py)."""

    name: str
    between: tuple[str, str] = Field(description="the two stations it joins")
    diameter_mm: float = Field(gt=0.0, le=5000.0)
    length_mm: float = Field(gt=0.0, le=50000.0)


class ShaftSpec(_Spec):
    """A shaft: stations in axial order, optional segments."""

    name: str
    stations: list[StationSpec] = Field(min_length=1)
    segments: list[SegmentSpec] = Field(default_factory=list)


class GearSpec(_Spec):
    """A gear (or one helix of a herringbone gear) on a station."""

    name: str
    station: str
    teeth: int = Field(ge=5, le=1000)
    profile_shift: float = Field(0.0, ge=-1.0, le=1.5)
    mass_kg: float = Field(gt=0.0)
    inertia_kg_m2: float | None = Field(None, gt=0.0, description="polar inertia; omit for a solid disc 1/2 m r^2")


class MeshSpec(_Spec):
    """An external helical mesh (one helix) or a herringbone mesh (two helices of opposite hand)."""

    name: str
    kind: Literal["helical", "herringbone"] = "helical"
    driver: list[str] = Field(min_length=1, max_length=2, description="driving gear(s), one per helix")
    driven: list[str] = Field(min_length=1, max_length=2, description="driven gear(s), one per helix")
    hand: Literal["right", "left"] = Field("right", description="hand of the (first) driving helix")
    normal_module_mm: float = Field(gt=0.0, le=100.0)
    normal_pressure_angle_deg: float = Field(20.0, gt=5.0, lt=45.0)
    helix_angle_deg: float = Field(ge=0.0, lt=45.0)
    face_width_mm: float = Field(gt=0.0, le=2000.0, description="face width of ONE helix")
    addendum_coeff: float = Field(1.0, gt=0.0, le=2.0)
    dedendum_coeff: float = Field(1.25, gt=0.0, le=2.5)
    working_centre_distance_mm: float | None = Field(None, gt=0.0)
    centre_angle_deg: float = Field(0.0, ge=-360.0, le=360.0, description="centre line driver -> driven from +x")
    cb_variant: Literal["iso", "paper"] = "iso"
    virtual_teeth: Literal["iso", "cos3"] = "iso"
    c_m_factor: float = Field(0.8, gt=0.0, le=1.5)
    wave: Literal["paper", "consistent"] = "paper"
    fourier_order: int = Field(5, ge=0, le=40)
    stiffness_scale: float = Field(1.0, gt=0.0, le=100.0)
    plane: Literal["transverse", "normal"] = Field(
        "transverse", description="plane of ISO's c' and c_gamma: 'transverse' (ISO 6336-1:2019 9.1) puts "
                                  "c b/cos^2(beta_b) on the normal mesh line, 'normal' c b (the paper's reading)")
    low_load_correction: bool = Field(False, description="ISO 6336-1 low-load factor from the mean tangential load")
    root_radius_coeff: float = Field(0.38, ge=0.0, le=0.6, description="basic-rack root fillet radius rho_fP/m_n")
    rim_thickness_mm: float | None = Field(None, gt=0.0, le=1000.0, description="s_R for ISO C_R; omit for solid")
    web_thickness_mm: float | None = Field(None, gt=0.0, le=2000.0, description="b_s for ISO C_R; omit for solid")
    mesh_phase: list[float] | None = Field(
        None, description="per helix, mesh periods in [0, 1); omit for [0.0] (or give stagger_mm instead)")
    stagger_mm: float | None = Field(
        None, ge=-2000.0, le=2000.0,
        description="herringbone: axial apex offset of helix 2 against helix 1 [mm], converted to the mesh phase "
                    "stagger_mm tan(beta_b)/p_bt (mod 1) of helix 2 (helix 1 at phase 0); instead of mesh_phase")
    te_phase_deg: list[float] = Field(default_factory=lambda: [0.0], description="per helix")
    static_error_um: list[float] = Field(default_factory=lambda: [0.0],
                                         description="per helix: constant position error e0 (delta = G q - e0 - e(t))")
    lead_error_um: list[float] = Field(
        default_factory=lambda: [0.0],
        description="per helix: helix slope deviation f_Hbeta of the pair [um], + = flank material growing from "
                    "the apex end to the outer end; enters e0 as -cos(beta_b) f_Hbeta/2 (docs/trains.md)")
    axial_misalignment_um: float = Field(
        0.0, ge=-10000.0, le=10000.0,
        description="axial position of the driving gear against the driven one along +z [um]; enters each "
                    "helix's e0 as -n_z z (+/- sin(beta_b) z for the two helices, docs/trains.md)")
    half_backlash_um: float = Field(1.0, ge=0.0, le=1000.0)
    te_amplitude_um: float | list[float] = Field(
        1.0, description="sinusoidal TE amplitude e [um], one value or one per helix, each in [0, 1000]")
    te_curve: list[str] | None = Field(
        None, description="per helix (one value for both): CSV of a measured TE curve with the columns "
                          "roll_angle_deg (or mesh_cycles) and te_um; '' for a helix without one; a relative "
                          "path is relative to the TOML file (docs/trains.md)")
    te_curve_period: Literal["mesh", "revolution"] = Field(
        "mesh", description="the curve covers one mesh cycle or one revolution of the driving gear")
    te_curve_harmonics: int = Field(10, ge=1, le=200,
                                    description="Fourier harmonics of the curve's period kept by the fit")
    damping_ratio: float = Field(0.075, ge=0.0, le=2.0)
    damping_in_contact_only: bool = False

    @property
    def n_helices(self) -> int:
        return 2 if self.kind == "herringbone" else 1

    @field_validator("te_curve", mode="after")
    @classmethod
    def _curve_paths(cls, v, info: ValidationInfo):
        """Relative CSV paths are taken relative to ``base_dir`` of the validation context (the TOML file's
        directory, see :func:`parse_train`), else to the working directory; stored absolute."""
        if v is None:
            return v
        base = Path((info.context or {}).get("base_dir") or ".")
        return [p if p == "" or Path(p).is_absolute() else str((base / p).resolve()) for p in v]

    @model_validator(mode="after")
    def _helices(self):
        n = self.n_helices
        problems = []
        for field in ("driver", "driven"):
            if len(getattr(self, field)) != n:
                problems.append(f"{field} = {getattr(self, field)} must name {n} gear(s) for kind = '{self.kind}'")
        for field in ("mesh_phase", "te_phase_deg", "static_error_um", "lead_error_um", "te_amplitude_um",
                      "te_curve"):
            v = getattr(self, field)
            if v is None or isinstance(v, float) or (len(v) == 1 and n == 2):
                continue
            if len(v) != n:
                problems.append(f"{field} = {v} must have {n} value(s) (one per helix)")
        if any(not 0.0 <= p < 1.0 for p in self.mesh_phase or ()):
            problems.append(f"mesh_phase = {self.mesh_phase} must lie in [0, 1) mesh periods")
        amps = [self.te_amplitude_um] if isinstance(self.te_amplitude_um, float) else self.te_amplitude_um
        if any(not 0.0 <= a <= 1000.0 for a in amps):
            problems.append(f"te_amplitude_um = {self.te_amplitude_um} must lie in [0, 1000] um")
        for field in ("static_error_um", "lead_error_um"):
            if any(not abs(x) <= 1000.0 for x in getattr(self, field)):
                problems.append(f"{field} = {getattr(self, field)} must lie in [-1000, 1000] um")
        problems += self._stagger_problems() + self._curve_problems()
        if problems:
            raise ValueError("\n".join(f"mesh '{self.name}': {p}" for p in problems))
        return self

    def _stagger_problems(self) -> list[str]:
        if self.stagger_mm is None:
            return []
        if self.mesh_phase is not None:
            return [f"give either mesh_phase (= {self.mesh_phase}) or stagger_mm (= {self.stagger_mm}), not both"]
        if self.kind != "herringbone":
            return [f"stagger_mm = {self.stagger_mm} needs kind = 'herringbone' (a stagger between two helices)"]
        if self.helix_angle_deg == 0.0:
            return [f"stagger_mm = {self.stagger_mm} needs helix_angle_deg > 0 (a spur gear's phase does not "
                    "change with an axial offset)"]
        return []

    def _curve_problems(self) -> list[str]:
        if self.te_curve is None or all(p == "" for p in self.te_curve):
            fields = type(self).model_fields
            unused = [f"{f} = {getattr(self, f)!r}" for f in ("te_curve_period", "te_curve_harmonics")
                      if getattr(self, f) != fields[f].default]
            return [f"{', '.join(unused)} without a te_curve: these settings only shape a measured TE curve; give "
                    "te_curve (a CSV per helix) or leave them out"] if unused else []
        out = []
        amp, ph = self.helix_values("te_amplitude_um"), self.helix_values("te_phase_deg")
        for h, path in enumerate(self.helix_values("te_curve")):
            if path == "":
                continue
            if amp[h] != 0.0:
                out.append(f"helix {h + 1} has te_curve = '{path}' and te_amplitude_um = {self.te_amplitude_um}: the "
                           f"measured curve replaces the sinusoid, set te_amplitude_um of that helix to 0")
            if ph[h] != 0.0:
                out.append(f"helix {h + 1} has te_curve = '{path}' and te_phase_deg = {self.te_phase_deg}: the curve "
                           "carries its own phase, set te_phase_deg of that helix to 0")
        return out

    def helix_values(self, field: str) -> list:
        """The per-helix values of ``field`` (one value given for two helices applies to both; an omitted
        mesh_phase is 0, an omitted te_curve '')."""
        v = getattr(self, field)
        if v is None:
            v = [0.0] if field == "mesh_phase" else [""]
        elif isinstance(v, float):
            v = [v]
        return list(v) * self.n_helices if len(v) == 1 else list(v)


class SpringSpec(_Spec):
    """Linear springs between two stations (or a station and "ground"), per direction."""

    name: str
    between: tuple[str, str] = Field(description='two stations, or a station and "ground"')
    lateral_N_per_m: float = Field(0.0, ge=0.0, description="on x and y")
    axial_N_per_m: float = Field(0.0, ge=0.0, description="on z")
    torsional_Nm_per_rad: float = Field(0.0, ge=0.0, description="on theta")
    damping_ratio: float | None = Field(None, ge=0.0, le=2.0,
                                        description="c = 2 zeta sqrt(k m_eff); omit for structural_damping_ratio")


class CouplingSpec(SpringSpec):
    """A coupling: springs between stations of two different shafts (joins them in the torque path)."""


class BallBearingSpec(_Spec):
    """A deep-groove ball bearing supporting a station (Hertz contact, radial clearance, cage)."""

    name: str
    station: str
    n_balls: int = Field(16, ge=3, le=100)
    ball_diameter_mm: float = Field(gt=0.0)
    pitch_diameter_mm: float = Field(gt=0.0)
    inner_conformity: float = Field(0.515, gt=0.5, le=0.6)
    outer_conformity: float = Field(0.525, gt=0.5, le=0.6)
    contact_angle_deg: float = Field(0.0, ge=0.0, lt=45.0)
    clearance_um: float = Field(30.0, ge=0.0, le=1000.0)
    clearance_kind: Literal["radial", "diametral"] = "radial"
    contact_constant_N_per_m1p5: float | None = Field(None, ge=1e6, le=1e13)
    damping_ratio: float = Field(0.0, ge=0.0, le=5.0, description="grounded damping c = 2 xi m_station omega_n")


class RollerBearingSpec(_Spec):
    """A cylindrical roller bearing supporting a station (line contact, exponent 10/9, radial clearance)."""

    name: str
    station: str
    n_rollers: int = Field(ge=3, le=200)
    roller_diameter_mm: float = Field(gt=0.0)
    pitch_diameter_mm: float = Field(gt=0.0)
    effective_length_mm: float = Field(gt=0.0)
    clearance_um: float = Field(0.0, ge=0.0, le=1000.0)
    clearance_kind: Literal["radial", "diametral"] = "radial"
    contact_constant_N_per_m10_9: float | None = Field(None, ge=1e6, le=1e13)
    damping_ratio: float = Field(0.0, ge=0.0, le=5.0, description="grounded damping c = 2 xi m_station omega_n")


class JournalBearingSpec(_Spec):
    """A plain journal bearing supporting a station (short-bearing film, half-Sommerfeld cavitation)."""

    name: str
    station: str
    diameter_mm: float = Field(gt=0.0, le=5000.0, description="journal diameter D")
    length_mm: float = Field(gt=0.0, le=5000.0, description="bearing length L (short-bearing theory: L/D <= 1)")
    radial_clearance_um: float = Field(gt=0.0, le=5000.0, description="radial clearance c")
    viscosity_Pa_s: float = Field(gt=0.0, le=10.0, description="dynamic viscosity of the oil film")

    @model_validator(mode="after")
    def _short(self):
        if self.length_mm > self.diameter_mm:
            raise ValueError(f"journal bearing '{self.name}': length_mm = {self.length_mm} exceeds diameter_mm = "
                             f"{self.diameter_mm}; the short-bearing law needs L/D <= 1")
        return self


class TrainLoad(_Spec):
    """Input torque (or the dimensionless mean load of the reference mesh) and the balancing output torque."""

    input_stations: list[str] = Field(min_length=1, description="share the input torque equally")
    output_stations: list[str] = Field(min_length=1, description="share the balancing output torque equally")
    input_torque_Nm: float | None = Field(None, ge=0.0)
    mean_load: float | None = Field(None, ge=0.0,
                                    description="f_m = lam_t F_t/(k_ref L) per helix of the reference mesh")
    fluctuation_ratio: float = Field(1.0, ge=0.0, le=100.0)
    fluctuation: Literal["balanced", "input_only"] = "balanced"
    fluctuation_frequency_ratio: float = Field(1.0, gt=0.0, le=100.0)

    @model_validator(mode="after")
    def _one_load(self):
        if (self.input_torque_Nm is None) == (self.mean_load is None):
            raise ValueError("set exactly one of load.input_torque_Nm and load.mean_load "
                             f"(got input_torque_Nm = {self.input_torque_Nm}, mean_load = {self.mean_load})")
        return self


class TrainExcitation(_Spec):
    """omega_e = omega_m / omega_n of the reference mesh, or the input speed."""

    frequency_ratio: float | None = Field(1.0, ge=1e-3, le=50.0)
    input_speed_rpm: float | None = Field(None, gt=0.0)

    @model_validator(mode="before")
    @classmethod
    def _speed_replaces_ratio(cls, data):
        if isinstance(data, dict) and data.get("input_speed_rpm") is not None and "frequency_ratio" not in data:
            data = {**data, "frequency_ratio": None}
        return data

    @model_validator(mode="after")
    def _one(self):
        if (self.frequency_ratio is None) == (self.input_speed_rpm is None):
            raise ValueError("set exactly one of excitation.frequency_ratio and excitation.input_speed_rpm")
        return self


class TrainScaling(_Spec):
    """Scales of the dimensionless form (docs/model.md §7)."""

    length_um: float = Field(1.0, gt=0.0, le=1e4)
    reference_mesh: str | None = Field(None, description="helix whose mean stiffness and m_e set the scales; "
                                                         "default the first helix of the first mesh")
    stiffness_N_per_m: float | None = Field(None, gt=0.0, description="reference stiffness of a train without meshes")
    mass_kg: float | None = Field(None, gt=0.0, description="reference mass of a train without meshes")


class TrainMaterial(_Spec):
    youngs_modulus_GPa: float = Field(206.0, gt=1.0, le=1000.0)
    poisson_ratio: float = Field(0.3, gt=0.0, lt=0.5)
    density_kg_m3: float = Field(7850.0, gt=0.0, le=30000.0)


class TrainConfig(_Spec):
    """A complete train (see the module docstring)."""

    name: str = "train"
    description: str = ""
    shafts: list[ShaftSpec] = Field(default_factory=list, description="at least one, unless the train is a "
                                                                       "planetary stage")
    gears: list[GearSpec] = Field(default_factory=list)
    meshes: list[MeshSpec] = Field(default_factory=list)
    springs: list[SpringSpec] = Field(default_factory=list)
    couplings: list[CouplingSpec] = Field(default_factory=list)
    ball_bearings: list[BallBearingSpec] = Field(default_factory=list)
    roller_bearings: list[RollerBearingSpec] = Field(default_factory=list)
    journal_bearings: list[JournalBearingSpec] = Field(default_factory=list)
    planetary: list[PlanetarySpec] = Field(default_factory=list, max_length=1,
                                           description="a planetary stage (one; docs/planetary.md)")
    load: TrainLoad | None = None
    excitation: TrainExcitation = Field(default_factory=TrainExcitation)
    scaling: TrainScaling = Field(default_factory=TrainScaling)
    material: TrainMaterial = Field(default_factory=TrainMaterial)
    gravity_m_s2: float = Field(9.81, ge=0.0, le=100.0)
    structural_damping_ratio: float = Field(0.02, ge=0.0, le=2.0)
    cage: Literal["rotating", "frozen"] = "rotating"
    cage_phase_deg: float = Field(0.0, ge=-360.0, le=360.0)
    integration: IntegrationConfig = Field(default_factory=IntegrationConfig,
                                           description="how commands integrate the train (not part of the model)")

    # ------------------------------------------------------------------ lookups
    def station_shaft(self) -> dict[str, str]:
        """Station name -> shaft name (a body of a planetary stage is a station and its own shaft)."""
        out = {st.name: sh.name for sh in self.shafts for st in sh.stations}
        out.update({b: b for p in self.planetary for b in p.stations()})
        return out

    def station(self, name: str) -> StationSpec:
        for p in self.planetary:
            dirs = p.stations().get(name)
            if dirs is not None:
                return StationSpec(name=name, dofs="".join("t" if d == "theta" else d for d in dirs))
        return next(st for sh in self.shafts for st in sh.stations if st.name == name)

    def gear(self, name: str) -> GearSpec:
        return next(g for g in self.gears if g.name == name)

    # ------------------------------------------------------------------ validation
    @model_validator(mode="after")
    def _holds_together(self):
        problems: list[str] = []
        if not self.shafts and not self.planetary:
            problems.append("shafts: a train needs at least one [[shafts]] table (or a [[planetary]] stage)")
        self._check_names(problems)
        if not problems:
            self._check_references(problems)
        if not problems:
            self._check_planetary(problems)
        if not problems:
            self._check_meshes(problems)
        if not problems:
            self._check_torque_path(problems)
        if problems:
            raise ValueError("\n".join(problems))
        return self

    def _named(self):
        for sh in self.shafts:
            yield "shaft", sh.name
            for st in sh.stations:
                yield "station", st.name
            for seg in sh.segments:
                yield "segment", seg.name
        for kind, items in (("gear", self.gears), ("mesh", self.meshes), ("spring", self.springs),
                            ("coupling", self.couplings), ("ball bearing", self.ball_bearings),
                            ("roller bearing", self.roller_bearings), ("journal bearing", self.journal_bearings)):
            for it in items:
                yield kind, it.name
        for p in self.planetary:
            yield "planetary stage", p.name
            for b in (*p.central_members.values(), *p.planet_names):
                yield "planetary body", b

    def _check_names(self, problems: list[str]) -> None:
        seen: dict[str, str] = {}
        for kind, name in self._named():
            if name == GROUND:
                problems.append(f"{kind} '{name}': the name '{GROUND}' is reserved")
            elif name in seen:
                problems.append(f"duplicate name '{name}' (used by a {seen[name]} and a {kind})")
            else:
                seen[name] = kind

    def _check_references(self, problems: list[str]) -> None:
        shaft_of = self.station_shaft()
        known = ", ".join(shaft_of)

        def need(owner: str, station: str) -> None:
            if station not in shaft_of:
                problems.append(f"{owner}: station '{station}' does not exist (stations: {known})")

        for sh in self.shafts:
            for seg in sh.segments:
                for st in seg.between:
                    if st not in shaft_of or shaft_of[st] != sh.name:
                        problems.append(f"segment '{seg.name}': station '{st}' is not a station of shaft '{sh.name}'")
        for g in self.gears:
            need(f"gear '{g.name}'", g.station)
            if g.station in shaft_of and self.station(g.station).dofs != "xyzt":
                problems.append(f"gear '{g.name}': station '{g.station}' must have all four DOFs (dofs = \"xyzt\")")
        gears = {g.name for g in self.gears}
        for m in self.meshes:
            for g in (*m.driver, *m.driven):
                if g not in gears:
                    problems.append(f"mesh '{m.name}': gear '{g}' does not exist (gears: {', '.join(gears) or 'none'})")
        for s in (*self.springs, *self.couplings):
            kind = "coupling" if isinstance(s, CouplingSpec) else "spring"
            for st in s.between:
                if not (st == GROUND and kind == "spring"):
                    need(f"{kind} '{s.name}'", st)
            if s.between[0] == s.between[1]:
                problems.append(f"{kind} '{s.name}' joins station '{s.between[0]}' to itself")
        for c in self.couplings:
            a, b = c.between
            if a in shaft_of and b in shaft_of and shaft_of[a] == shaft_of[b]:
                problems.append(f"coupling '{c.name}' joins stations '{a}' and '{b}' of the same shaft "
                                f"'{shaft_of[a]}' (use a spring or a segment)")
        for b in (*self.ball_bearings, *self.roller_bearings, *self.journal_bearings):
            need(f"bearing '{b.name}'", b.station)
            if b.station in shaft_of and not {"x", "y"} <= set(self.station(b.station).directions):
                problems.append(f"bearing '{b.name}': station '{b.station}' has no x and y DOFs")
        if self.load is not None:
            for st in (*self.load.input_stations, *self.load.output_stations):
                need("load", st)
                if st in shaft_of and "theta" not in self.station(st).directions:
                    problems.append(f"load: station '{st}' has no rotation DOF for a torque")
        if self.scaling.reference_mesh is not None and self.scaling.reference_mesh not in {m.name for m in self.meshes}:
            problems.append(f"scaling.reference_mesh = '{self.scaling.reference_mesh}' is not a mesh")
        if not self.meshes and not self.planetary and (self.scaling.stiffness_N_per_m is None
                                                       or self.scaling.mass_kg is None):
            problems.append("a train without meshes needs scaling.stiffness_N_per_m and scaling.mass_kg")

    def _check_meshes(self, problems: list[str]) -> None:
        shaft_of = self.station_shaft()
        gshaft = {g.name: shaft_of[g.station] for g in self.gears}
        used: dict[str, str] = {}
        for m in self.meshes:
            for d, n in zip(m.driver, m.driven):
                if gshaft[d] == gshaft[n]:
                    problems.append(f"mesh '{m.name}': gears '{d}' and '{n}' are both on shaft '{gshaft[d]}'")
            for side in (m.driver, m.driven):
                if len(side) == 2 and gshaft[side[0]] != gshaft[side[1]]:
                    problems.append(f"mesh '{m.name}': the helices of a herringbone gear must be on one shaft "
                                    f"('{side[0]}' is on '{gshaft[side[0]]}', '{side[1]}' on '{gshaft[side[1]]}')")
                if len(side) == 2 and side[0] == side[1]:
                    problems.append(f"mesh '{m.name}': the two helices name the same gear '{side[0]}'")
            for side in (m.driver, m.driven):
                for g in side:
                    if g in used:
                        problems.append(f"gear '{g}' is in both mesh '{used[g]}' and mesh '{m.name}' "
                                        "(one mesh per gear; give the idler two gears)")
                    used[g] = m.name

    def stage_couplings(self) -> list[tuple[CouplingSpec, str, str]]:
        """(coupling, shaft station, stage body) of every coupling that joins a shaft station to a body of the
        planetary stage (the order of ``between`` as given)."""
        bodies = {b for p in self.planetary for b in p.stations()}
        out = []
        for c in self.couplings:
            a, b = c.between
            if b in bodies and a not in bodies:
                out.append((c, a, b))
            elif a in bodies and b not in bodies:
                out.append((c, b, a))
        return out

    def held_member(self) -> str | None:
        """The central member of the stage beside shafts that is held (speed 0): neither joined to a shaft by a
        torsional coupling nor a load station; None unless exactly one is."""
        p = self.planetary[0]
        used = {body for c, _, body in self.stage_couplings() if c.torsional_Nm_per_rad > 0.0}
        if self.load is not None:
            used |= {*self.load.input_stations, *self.load.output_stations}
        free = [m for m, name in p.central_members.items() if name not in used]
        return free[0] if len(free) == 1 else None

    def _check_planetary(self, problems: list[str]) -> None:
        """The load of a planetary stage: input and output on two different central members, the third held."""
        if not self.planetary:
            return
        if self.shafts:
            self._check_beside_shafts(problems)
            return
        p = self.planetary[0]
        if self.load is None:
            problems.append(f"planetary.{p.name}: a train with a planetary stage needs a [load] section (input and "
                            f"output members among {', '.join(p.central_members.values())})")
            return
        central = {v: k for k, v in p.central_members.items()}
        for fld in ("stiffness_N_per_m", "mass_kg"):
            if getattr(self.scaling, fld) is not None:
                problems.append(f"scaling.{fld} = {getattr(self.scaling, fld)}: a planetary stage's scales come from "
                                "its sun-planet mesh (k_ref its mean stiffness, m_e of sun and planet); omit it")
        others = [b.name for b in (*self.ball_bearings, *self.roller_bearings, *self.journal_bearings)]
        if others:
            problems.append(f"planetary.{p.name}: rolling and journal bearings on a planetary stage's bodies are not "
                            f"supported yet (bearings: {', '.join(others)}); the planet bearings are "
                            "planets.bearing_N_per_m and the supports sun/ring/carrier.support")
        ends = []
        for side in ("input_stations", "output_stations"):
            st = getattr(self.load, side)
            if len(st) != 1 or st[0] not in central:
                problems.append(f"load.{side} = {st}: name one central member of planetary stage '{p.name}' "
                                f"({', '.join(p.central_members.values())})")
            else:
                ends.append(central[st[0]])
        if len(ends) == 2:
            if ends[0] == ends[1]:
                problems.append(f"load: input and output are both '{self.load.input_stations[0]}'")
                return
            held = next(m for m in central.values() if m not in ends)
            if p.member(held).support.torsional_Nm_per_rad == "free":
                problems.append(f"planetary.{p.name}.{held}.support.torsional_Nm_per_rad = 'free': the member that is "
                                "neither input nor output must be held (a torsional stiffness or 'grounded'), else "
                                "the stage has two free rotations")

    def _check_beside_shafts(self, problems: list[str]) -> None:
        """A stage beside shafts (docs/planetary.md, "A stage beside shafts"): joined only by torsional or axial
        couplings between a shaft station and a central member, loads on shafts or central members, exactly one
        central member held (neither coupled in rotation nor loaded), no station bearings on its bodies."""
        p = self.planetary[0]
        stage = f"planetary.{p.name}"
        bodies = p.stations()
        central = set(p.central_members.values())
        if self.load is None:
            problems.append(f"{stage}: a train with a planetary stage needs a [load] section")
            return
        for fld in ("stiffness_N_per_m", "mass_kg"):
            if getattr(self.scaling, fld) is not None:
                problems.append(f"scaling.{fld} = {getattr(self.scaling, fld)}: the scales of a train with meshes "
                                "come from its reference mesh; omit it")
        for c in self.couplings:
            a, b = c.between
            if a in bodies and b in bodies:
                problems.append(f"coupling '{c.name}' joins two bodies of planetary stage '{p.name}' ('{a}', '{b}'); "
                                "a coupling joins a shaft station to a central member (use a spring)")
        for c, shaft_st, body in self.stage_couplings():
            if body not in central:
                problems.append(f"coupling '{c.name}': '{body}' is a planet; a coupling joins a shaft station to a "
                                f"central member of stage '{p.name}' ({', '.join(sorted(central))})")
            elif c.lateral_N_per_m > 0.0:
                problems.append(f"coupling '{c.name}': lateral_N_per_m = {c.lateral_N_per_m:g} joins shaft station "
                                f"'{shaft_st}' to '{body}', but a stage's x and y are in the carrier frame, which turns, "
                                "and a shaft's in the fixed frame: only theta and z (along the common axis) are the "
                                "same in both; give torsional_Nm_per_rad and/or axial_N_per_m only (lateral_N_per_m "
                                "must be 0)")
        for s in self.springs:
            a, b = s.between
            if s.lateral_N_per_m > 0.0 and ((a in bodies) != (b in bodies)) and GROUND not in s.between:
                problems.append(f"spring '{s.name}': lateral_N_per_m = {s.lateral_N_per_m:g} joins a shaft station to "
                                "a body of the stage, whose x and y are in the turning carrier frame; give 0")
        others = [b.name for b in (*self.ball_bearings, *self.roller_bearings, *self.journal_bearings)
                  if b.station in bodies]
        if others:
            problems.append(f"{stage}: rolling and journal bearings on a planetary stage's bodies are not supported "
                            f"(bearings: {', '.join(others)}); use sun/ring/carrier.support")
        for side in ("input_stations", "output_stations"):
            st = getattr(self.load, side)
            on_stage = [x for x in st if x in bodies]
            if on_stage and (len(st) != 1 or st[0] not in central):
                problems.append(f"load.{side} = {st}: name shaft stations or one central member of planetary stage "
                                f"'{p.name}' ({', '.join(sorted(central))})")
        if problems:
            return
        if self.held_member() is None:
            used = sorted({body for c, _, body in self.stage_couplings() if c.torsional_Nm_per_rad > 0.0}
                          | ({*self.load.input_stations, *self.load.output_stations} & central))
            rest = sorted(central - set(used))
            problems.append(f"{stage}: exactly one central member must be held (neither joined to a shaft by a "
                            f"torsional coupling nor a load station); coupled or loaded: {', '.join(used) or 'none'}; "
                            f"neither: {', '.join(rest) or 'none'} (with none held the stage has no reaction, with two "
                            "its speeds are not determined)")
            return
        held = self.held_member()
        if p.member(held).support.torsional_Nm_per_rad == "free":
            problems.append(f"{stage}.{held}.support.torsional_Nm_per_rad = 'free': the held member (neither coupled "
                            "nor loaded) must be held (a torsional stiffness or 'grounded')")

    def shaft_graph(self) -> dict[str, list[tuple[str, str]]]:
        """Shaft -> [(neighbour shaft, joining element name)] over meshes, couplings and planetary stages."""
        shaft_of = self.station_shaft()
        gshaft = {g.name: shaft_of[g.station] for g in self.gears}
        graph: dict[str, list[tuple[str, str]]] = {sh.name: [] for sh in self.shafts}
        for p in self.planetary:
            bodies = p.stations()
            graph.update({b: [] for b in bodies})
            for pl in p.planet_names:
                for m in ("sun", "ring", "carrier"):
                    c = p.central_members[m]
                    if c in bodies:
                        graph[c].append((pl, f"{c}-{pl.rsplit('.', 1)[1]}"))
                        graph[pl].append((c, f"{c}-{pl.rsplit('.', 1)[1]}"))
        for m in self.meshes:
            a, b = gshaft[m.driver[0]], gshaft[m.driven[0]]
            graph[a].append((b, m.name))
            graph[b].append((a, m.name))
        for c in self.couplings:
            a, b = (shaft_of[s] for s in c.between)
            graph[a].append((b, c.name))
            graph[b].append((a, c.name))
        return graph

    def _check_torque_path(self, problems: list[str]) -> None:
        if self.load is None:
            if self.meshes:
                problems.append("a train with meshes needs a [load] section (input and output stations)")
            return
        if self.planetary and not self.shafts:
            return  # _check_planetary: one central member each, joined through the planets
        shaft_of = self.station_shaft()
        graph = self.shaft_graph()
        for side in ("input_stations", "output_stations"):
            shafts = {shaft_of[s] for s in getattr(self.load, side)}
            if len(shafts) > 1:
                problems.append(f"load.{side} = {getattr(self.load, side)} lie on different shafts {sorted(shafts)}")
        start = shaft_of[self.load.input_stations[0]]
        goal = shaft_of[self.load.output_stations[0]]
        reached = {start}
        todo = [start]
        while todo:
            s = todo.pop()
            for n, _ in graph[s]:
                if n not in reached:
                    reached.add(n)
                    todo.append(n)
        if goal not in reached:
            problems.append(
                f"the torque path does not connect the input (stations {self.load.input_stations} on shaft "
                f"'{start}') to the output (stations {self.load.output_stations} on shaft '{goal}'): "
                f"no chain of meshes or couplings joins them (shafts reached from the input: {sorted(reached)})")


def _named_loc(loc: tuple, data) -> str:
    """A pydantic location with list indices replaced by the element's name (``meshes.stage1.face_width_mm``)."""
    parts, node = [], data
    for p in loc:
        if isinstance(p, int) and isinstance(node, list) and p < len(node):
            node = node[p]
            name = node.get("name") if isinstance(node, dict) else None
            parts.append(str(name) if isinstance(name, str) and name else str(p))
        else:
            node = node.get(p) if isinstance(node, dict) else None
            parts.append(str(p))
    return ".".join(parts)


def _format(err: ValidationError, data=None) -> list[str]:
    return validation_messages(err, lambda loc: _named_loc(loc, data))


def parse_train(data: dict, source: str = "train configuration", base_dir: str | Path | None = None) -> TrainConfig:
    """Validate a train given as a nested dict; :class:`ConfigError` lists every problem.

    Relative file paths in it (``meshes.*.te_curve``) are taken relative to ``base_dir``; by default the
    directory of ``source`` when ``source`` names an existing file (a TOML file read by the caller), else
    the working directory.
    """
    if base_dir is None:
        src = Path(source)
        base_dir = src.parent if src.suffix and src.is_file() else Path.cwd()
    try:
        return TrainConfig.model_validate(data, context={"base_dir": str(base_dir)})
    except ValidationError as err:
        raise ConfigError(_format(err, data), source) from None


def load_train(path_or_name: str | Path) -> TrainConfig:
    """A train from a TOML file or one of the built-in :data:`PRESETS`."""
    name = str(path_or_name)
    path = PRESET_DIR / f"{name}.toml" if name in PRESETS and not Path(name).exists() else Path(path_or_name)
    if not path.is_file():
        raise ConfigError([f"file '{path}' does not exist (give a TOML file or one of: {', '.join(PRESETS)})"], name)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise ConfigError([f"not valid TOML: {err}"], str(path)) from None
    data.setdefault("name", path.stem)
    return parse_train(data, str(path))
