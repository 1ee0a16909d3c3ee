"""Time integration of a crossing: the shared set-up (`crossing`), bonded (`bonded`) and
Hertzian (`hertz`) contact stepped by compiled kernels (`kernels`), and the sparse reference
solver (`reference`). `simulate` picks the contact law of the settings."""

from __future__ import annotations


def simulate(infra, train, profile, settings, record_dofs, cache: dict | None = None):
    """Integrate one crossing (`crossing.RawResponse`), recording the given infrastructure DOFs
    (natural numbering), with the contact of ``settings.contact``: "bonded" or "hertz".

    ``cache``: a dict kept across crossings of this same ``infra`` (e.g. a campaign's bridge
    state): the factorised operators are stored there per time step and scheme and reused, so
    many crossings cost one factorisation (results are identical to separate runs)."""
    if settings.contact == "hertz":
        from .hertz import simulate_hertz

        return simulate_hertz(infra, train, profile, settings, record_dofs, cache)
    from .bonded import simulate_bonded

    return simulate_bonded(infra, train, profile, settings, record_dofs, cache)
