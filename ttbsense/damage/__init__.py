"""Damage and defects, one package: bridge damage (`bridge`: stiffness loss, cracks, support
changes, added mass), track defects (`track`: hanging sleepers) and local rail and wheel defects
(`rail_wheel`: dipped joints, steps, wheel flats)."""
