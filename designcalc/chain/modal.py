"""Linearized modal analysis of a chain, one state per clutch-damper stage and side.

Linearization (Li 2015, "net backlash zero, one stage of the clutch damper activated"): every
clearance contact and gear mesh is closed (stiffness K or R_a R_b k terms active, no gap), every
clutch damper is replaced by the stiffness K_j of one stage (its Coulomb hysteresis is dropped: a
dry-friction element has no linearization; its stage-proportional damping c_s K_j stays, Saleh
2015, Eq. 11), ground and driven inertias are fixed. Then

    M q̈ + C q̇ + K q = 0,       K = Σ_e k_e g_e g_eᵀ,  C = Σ_e c_e g_e g_eᵀ  (free rows/columns)

and the generalized eigenproblem K φ = ω² M φ (``scipy.linalg.eigh``) gives natural frequencies
f = ω/2π [Hz] and mass-normalized mode shapes (φᵀMφ = 1, largest component positive). Modal
damping ratios are ζ_i = φ_iᵀ C φ_i / (2 ω_i) (the classical-damping approximation, exact for
proportional damping; None for rigid-body modes). The strain-energy share of element e in mode i
is ½ k_e (g_eᵀφ_i)² / Σ_e ½ k_e (g_eᵀφ_i)²; the dominant element is the largest share.

For one and two degrees of freedom, :func:`closed_form_frequencies` evaluates sympy-derived closed
forms (derived once, lambdified once), and :data:`CLOSED_FORM_LATEX` holds them for reports.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg import eigh

from ..elements.damper import ClutchDamper, roman
from .elements import ClearanceContact, ClutchDamperCoupling, Inertia, Spring, ViscousDamper
from .model import ChainModel


@dataclass(frozen=True)
class StageChoice:
    """One linearization choice of a clutch damper: side ('drive'/'coast'), stage number (Krak 2016,
    Fig. 1), its stiffness K_j [N·m/rad] and its datasheet number (preloads not counted)."""

    side: str
    number: int
    stiffness: float
    datasheet: int = 0

    @property
    def label(self) -> str:
        return f"stage {roman(self.number)} {self.side}"

    @property
    def datasheet_label(self) -> str:
        return f"stage {self.datasheet} {self.side}"


def stage_choices(damper: ClutchDamper) -> list[StageChoice]:
    """The stages of a clutch damper to linearize about, coast and drive.

    Preload jumps and the zero-stiffness clearance are skipped; an end stage continued by the
    foundation's extension of the last slope (two pieces with equal slope, no jump) counts once.
    A stage around θ = 0 without clearance (side '±') is listed on both sides.
    """
    out = []
    seen = set()
    stages = damper.stages
    for n, st in enumerate(stages):
        if st.preload or st.number == 0:
            continue
        prev = stages[n - 1] if n > 0 else None
        nxt = stages[n + 1] if n + 1 < len(stages) else None
        if st.side == "+" and prev is not None and not prev.preload and prev.side == "+" \
                and prev.stiffness == st.stiffness:
            continue  # extension of the previous drive stage
        if st.side == "-" and nxt is not None and not nxt.preload and nxt.side == "-" \
                and nxt.stiffness == st.stiffness:
            continue  # extension (coast stages are ordered outward to the left)
        sides = {"+": ["drive"], "-": ["coast"], "±": ["drive", "coast"]}[st.side]
        for side in sides:
            key = (side, st.number)
            if key not in seen:
                seen.add(key)
                out.append(StageChoice(side=side, number=st.number, stiffness=st.stiffness, datasheet=st.datasheet))
    order = {"drive": 0, "coast": 1}
    return sorted(out, key=lambda c: (c.number, order[c.side]))


@dataclass(frozen=True)
class ModalState:
    """Modal properties of one linearization state (SI; frequencies in Hz)."""

    label: str
    side: str
    stage: str | None
    dof_names: tuple
    element_names: tuple
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    frequencies_hz: np.ndarray
    damping_ratios: tuple
    mode_shapes: np.ndarray  # (n_modes, n_dof): row i is mode i
    energy_shares: np.ndarray  # (n_modes, n_elements)
    #: the same state named after the datasheet (stages 1, 2, 3 outward, preloads not counted)
    label_datasheet: str | None = None
    stage_datasheet: str | None = None

    @property
    def dominant_elements(self) -> list[str | None]:
        out = []
        for row in self.energy_shares:
            out.append(self.element_names[int(np.argmax(row))] if np.any(row > 0) else None)
        return out

    def to_dict(self) -> dict:
        return {"label": self.label, "side": self.side, "stage": self.stage,
                "label_datasheet": self.label_datasheet, "stage_datasheet": self.stage_datasheet,
                "dof_names": list(self.dof_names),
                "M": self.M.tolist(), "K": self.K.tolist(), "C": self.C.tolist(),
                "frequencies_hz": self.frequencies_hz.tolist(),
                "damping_ratios": list(self.damping_ratios),
                "mode_shapes": self.mode_shapes.tolist(),
                "dominant_elements": self.dominant_elements,
                "element_names": list(self.element_names),
                "strain_energy_shares": self.energy_shares.tolist()}


def element_matrices(model: ChainModel, choice: dict[int, float]) -> tuple[list, list]:
    """Per-element (k_e, c_e) of the linearization; ``choice`` maps clutch index -> stiffness."""
    ks, cs = [], []
    for e, c in enumerate(model.couplings):
        if isinstance(c, Spring):
            ks.append(c.stiffness)
            cs.append(c.damping)
        elif isinstance(c, ViscousDamper):
            ks.append(0.0)
            cs.append(c.damping)
        elif isinstance(c, ClutchDamperCoupling):
            k = choice[e]
            ks.append(k)
            cs.append(c.damper.stage_damping * k)
        elif isinstance(c, ClearanceContact):
            ks.append(c.stiffness)
            cs.append(c.damping)
        else:
            raise TypeError(type(c))
    return ks, cs


def linearize(model: ChainModel, choice: dict[int, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(M, K, C, G_f) of the free inertias for one stage choice (see module docstring)."""
    ks, cs = element_matrices(model, choice)
    Gf = model.kinematics[:, model.free]
    K = Gf.T @ np.diag(ks) @ Gf
    C = Gf.T @ np.diag(cs) @ Gf
    return model.mass_matrix.copy(), K, C, Gf


def modes(M: np.ndarray, K: np.ndarray, C: np.ndarray, Gf: np.ndarray | None = None,
          ks: list | None = None):
    """Solve K φ = ω² M φ.

    Parameters
    ----------
    M, K, C : ndarray
        Mass [kg·m²], stiffness [N·m/rad] and damping [N·m·s/rad] matrices (symmetric, M SPD).
    Gf : ndarray, optional
        Element kinematic rows on the free inertias (for strain-energy shares).
    ks : list of float, optional
        Element stiffnesses matching ``Gf`` rows.

    Returns
    -------
    (frequencies_hz, damping_ratios, shapes, shares)
        Ascending f [Hz] (rigid-body modes exactly 0), ζ_i = φᵢᵀCφᵢ/(2ωᵢ) (None for rigid
        modes), mass-normalized shapes as rows (largest component positive), shares (modes ×
        elements, rows sum to 1).
    """
    w2, phi = eigh(K, M)
    scale = max(float(np.max(np.abs(w2))), 1e-300)
    w2 = np.where(np.abs(w2) < 1e-10 * scale, 0.0, w2)
    w = np.sqrt(np.maximum(w2, 0.0))
    shapes = phi.T.copy()
    for i in range(len(shapes)):
        j = int(np.argmax(np.abs(shapes[i])))
        if shapes[i, j] < 0:
            shapes[i] = -shapes[i]
    zeta = []
    for i in range(len(w)):
        zeta.append(float(shapes[i] @ C @ shapes[i] / (2 * w[i])) if w[i] > 0 else None)
    shares = np.zeros((len(w), 0))
    if Gf is not None and ks is not None:
        strain = 0.5 * np.asarray(ks)[None, :] * (shapes @ Gf.T) ** 2
        tot = strain.sum(axis=1, keepdims=True)
        shares = np.divide(strain, tot, out=np.zeros_like(strain), where=tot > 0)
    return w / (2 * math.pi), tuple(zeta), shapes, shares


def modal_analysis(model: ChainModel) -> list[ModalState]:
    """Linearized modes of a chain, one state per clutch-damper stage and side.

    Parameters
    ----------
    model : ChainModel
        The chain; contacts and meshes are taken closed, ground and driven inertias fixed.

    Returns
    -------
    list of ModalState
        Ordered by stage number, drive before coast (all combinations when the chain has several
        clutch dampers; a single 'linear' state when it has none). Frequencies [Hz], ζ [-],
        mass-normalized shapes [1/√(kg·m²)], strain-energy shares [-].

    Notes
    -----
    Linearization of Li 2015 ("net backlash zero, one stage activated"); see the module
    docstring for ζ and the strain-energy share. Valid for small motions inside one stage with all
    clearances closed; Coulomb hysteresis is not represented.
    """
    clutches = model.clutch_indices
    per = [stage_choices(model.couplings[e].damper) for e in clutches]
    out = []
    names = tuple(model.names[n] for n in model.free)
    enames = tuple(c.name for c in model.couplings)
    combos = list(itertools.product(*per)) if clutches else [()]
    for combo in combos:
        choice = {e: ch.stiffness for e, ch in zip(clutches, combo)}
        M, K, C, Gf = linearize(model, choice)
        ks, _ = element_matrices(model, choice)
        f, z, shapes, shares = modes(M, K, C, Gf, ks)
        if combo:
            label = " / ".join(ch.label for ch in combo) if len(combo) > 1 else combo[0].label
            side = combo[0].side
            stage = roman(combo[0].number)
            label_ds = " / ".join(ch.datasheet_label for ch in combo)
            stage_ds = str(combo[0].datasheet)
        else:
            label, side, stage, label_ds, stage_ds = "linear", "drive", None, None, None
        out.append(ModalState(label=label, side=side, stage=stage, dof_names=names, element_names=enames,
                              M=M, K=K, C=C, frequencies_hz=f, damping_ratios=z, mode_shapes=shapes,
                              energy_shares=shares, label_datasheet=label_ds, stage_datasheet=stage_ds))
    return out


def chain_from_sdof(model) -> ChainModel:
    """The single-inertia rig (``designcalc.sdof.model.SdofStepModel``) as a one-DOF chain: inertia J,
    clutch damper and viscous damping C to ground (Krak 2016, Eq. 15; the Coulomb torque T_c
    has no linearization and is dropped)."""
    from .elements import AppliedTorque

    return ChainModel(
        inertias=(Inertia("J", model.inertia), Inertia("ground", kind="ground")),
        couplings=(ClutchDamperCoupling("damper", "J", "ground", model.damper),
                   ViscousDamper("C", "J", "ground", model.damping)),
        loads=(AppliedTorque("excitation", "J", model.excitation),))


# -------------------------------------------------------------------------------- closed forms
CLOSED_FORM_LATEX = {
    1: r"\omega_1 = \sqrt{\frac{K}{J}}, \qquad \zeta_1 = \frac{C}{2\sqrt{K J}}",
    2: None,  # filled from sympy below
}


@lru_cache(maxsize=None)
def _two_dof():
    import sympy as sp

    J1, J2, k11, k12, k22, w2 = sp.symbols("J_1 J_2 k_11 k_12 k_22 omega^2", positive=True)
    Msym = sp.diag(J1, J2)
    Ksym = sp.Matrix([[k11, k12], [k12, k22]])
    roots = sp.solve(sp.Eq((Ksym - w2 * Msym).det(), 0), w2)
    roots = sorted(roots, key=lambda r: sp.count_ops(r))
    # order: the root with the minus sign first
    lo = [r for r in roots if "-" in str(sp.srepr(r))]
    exprs = [sp.simplify(r) for r in roots]
    f = sp.lambdify((J1, J2, k11, k12, k22), exprs, "numpy")
    latex = r"\omega_{1,2}^2 = " + sp.latex(exprs[0]) + r",\ " + sp.latex(exprs[1])
    del lo
    return f, latex


def closed_form_frequencies(M: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Natural frequencies [Hz] from the sympy closed forms (1 or 2 DOF, diagonal M), ascending."""
    n = M.shape[0]
    if n == 1:
        return np.array([math.sqrt(max(K[0, 0], 0.0) / M[0, 0]) / (2 * math.pi)])
    if n == 2:
        f, _ = _two_dof()
        vals = np.array(f(M[0, 0], M[1, 1], K[0, 0], K[0, 1], K[1, 1]), dtype=complex).real
        return np.sort(np.sqrt(np.maximum(vals, 0.0))) / (2 * math.pi)
    raise ValueError("closed forms exist for 1 and 2 degrees of freedom only")


def closed_form_latex(n_dof: int) -> str | None:
    """LaTeX of the closed-form natural frequencies for 1 or 2 DOF (None otherwise)."""
    if n_dof == 1:
        return CLOSED_FORM_LATEX[1]
    if n_dof == 2:
        return _two_dof()[1]
    return None


# -------------------------------------------------------------------------------- model dispatch
def analyse_model(model) -> list[ModalState]:
    """Modal states of a chain or of a single-inertia ``SdofStepModel`` (as a 1-DOF chain)."""
    from ..sdof.model import SdofStepModel

    if isinstance(model, SdofStepModel):
        model = chain_from_sdof(model)
    if not isinstance(model, ChainModel):
        from ..errors import InputError

        raise InputError("case.model", type(model).__name__, "modal analysis needs a chain or sdof-step case")
    return modal_analysis(model)


def modal_document(states: list[ModalState]) -> dict:
    """The numbers of the ``modal.json`` document (``designcalc modal``; the application layer adds
    the case header, :mod:`designcalc.app`)."""
    return {"states": [s.to_dict() for s in states]}


#: equations the report prints with the modal table (LaTeX, citation, status tag)
MODAL_EQUATIONS = (
    {"name": "equations of motion",
     "latex": r"\mathbf{M}\ddot{\mathbf{q}} + \mathbf{C}\dot{\mathbf{q}} + \mathbf{K}\mathbf{q} = \mathbf{0},"
              r"\quad \mathbf{K} = \sum_e k_e \mathbf{g}_e \mathbf{g}_e^{\mathsf T}",
     "citation": "Saleh 2015, Eq. 1; Li 2015, Eqs. 1-4 (linearized: backlash closed, one clutch stage)",
     "status": "[RECON]"},
    {"name": "gear mesh kinematics",
     "latex": r"\delta_{ij} = R_i\theta_i - R_j\theta_j,\quad k_\theta = k R_i R_j",
     "citation": "Li 2015, Eqs. 1-4", "status": "[RECON]"},
    {"name": "refined clutch damping",
     "latex": r"T_v = \frac{\beta}{\omega_1} K_D(\theta)\,\dot\theta",
     "citation": "Saleh 2015, Eqs. 11-12 (beta dimensionless on t = omega_1 t)", "status": "[SEED + DERIVED]"},
    {"name": "generalized eigenproblem",
     "latex": r"\mathbf{K}\boldsymbol\phi_i = \omega_i^2 \mathbf{M}\boldsymbol\phi_i,\quad "
              r"\boldsymbol\phi_i^{\mathsf T}\mathbf{M}\boldsymbol\phi_i = 1,\quad "
              r"\zeta_i = \frac{\boldsymbol\phi_i^{\mathsf T}\mathbf{C}\boldsymbol\phi_i}{2\omega_i}",
     "citation": "standard modal analysis (classical-damping approximation for zeta)", "status": "[DERIVED]"},
    {"name": "strain-energy share",
     "latex": r"s_{ie} = \frac{k_e (\mathbf{g}_e^{\mathsf T}\boldsymbol\phi_i)^2}"
              r"{\sum_{e'} k_{e'} (\mathbf{g}_{e'}^{\mathsf T}\boldsymbol\phi_i)^2}",
     "citation": "standard modal analysis", "status": "[DERIVED]"},
)
