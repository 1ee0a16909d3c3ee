"""A meshed Euler–Bernoulli beam: nodes, element properties, DOF numbers and the probe row N(x).

The same probe row places an axle load (Nᵀ·F), reads the beam under a wheel (N·u) and serves
every sensor (displacement N·u, rotation N'·u, curvature N''·u).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .elements import beam_mass, beam_stiffness, hermite


@dataclass(frozen=True, eq=False)
class Beam:
    """Beam mesh with global DOF numbers; positions in track coordinates (m)."""

    name: str
    node_x_m: np.ndarray
    EI_Nm2: np.ndarray          # per element (n_el,), or at both element ends (n_el, 2)
    mass_kg_m: np.ndarray       # per element
    dof_w: np.ndarray           # global DOF of each node's deflection
    dof_theta: np.ndarray       # global DOF of each node's rotation

    @property
    def n_nodes(self) -> int:
        return len(self.node_x_m)

    @property
    def EI_ends_Nm2(self) -> np.ndarray:
        """(n_el, 2) bending stiffness at the left and right end of each element."""
        EI = np.asarray(self.EI_Nm2, float)
        return EI if EI.ndim == 2 else np.stack([EI, EI], axis=1)

    @property
    def element_length_m(self) -> np.ndarray:
        return np.diff(self.node_x_m)

    @property
    def element_dofs(self) -> np.ndarray:
        """(n_el, 4) global DOFs (w₁, θ₁, w₂, θ₂) of each element."""
        return np.stack(
            [self.dof_w[:-1], self.dof_theta[:-1], self.dof_w[1:], self.dof_theta[1:]], axis=1
        )

    def element_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """(k_e, m_e) of every element, each (n_el, 4, 4)."""
        a = self.element_length_m
        return beam_stiffness(self.EI_Nm2, a), beam_mass(self.mass_kg_m, a)

    def locate(self, x_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Element index, local coordinate ξ and an on-beam mask for positions x (m).

        A point on an interior node belongs to the element on its right; the last node belongs to
        the last element. Points off the beam get element 0, ξ = 0 and mask False.
        """
        x = np.asarray(x_m, float)
        nodes = self.node_x_m
        inside = (x >= nodes[0]) & (x <= nodes[-1])
        elem = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, len(nodes) - 2)
        xi = np.where(inside, x - nodes[elem], 0.0)
        elem = np.where(inside, elem, 0)
        return elem, xi, inside

    def probe(self, x_m: np.ndarray, derivative: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """Global DOFs (…, 4) and weights (…, 4) of ∂ᵈw/∂xᵈ at x; zero weights off the beam."""
        dofs, (weights,), _ = self.probes(x_m, (derivative,))
        return dofs, weights

    def probes(self, x_m: np.ndarray, derivatives=(0, 1, 2)):
        """(DOFs (…, 4), weights of each derivative (…, 4), on-beam mask) at x, locating once."""
        elem, xi, inside = self.locate(x_m)
        a = self.element_length_m[elem]
        return (self.element_dofs[elem], tuple(hermite(xi, a, d) * inside[..., None] for d in derivatives),
                inside)
