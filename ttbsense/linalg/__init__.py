"""Linear algebra of the constant track + bridge matrices: the banded Cholesky factor and its
compiled solves (`banded`), windowed columns of A₀⁻¹ (`compliance`) and the lowest natural
frequencies by subspace iteration on the factor (`modes`)."""
