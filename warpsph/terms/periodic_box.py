"""The periodic box: positions wrapped back into the box after every step."""

from __future__ import annotations

from ..kernels import hydro
from .base import Term


class PeriodicBox(Term):
    """Along each axis a with period_a > 0, x_a into [box_lo_a, box_lo_a + period_a); open axes
    (period 0) are left alone. The 1-D tube with its mirror image is periodic along x only, the
    3-D Sod box along x, y, z."""

    name = "periodic_box"

    @classmethod
    def wanted(cls, params, scheme) -> bool:
        return scheme.periodic

    def __init__(self, setup):
        st = setup.state
        self.launcher = setup.launcher  # the wrap is a row-local launch
        self.box_lo, self.period = st.vector(*setup.scheme.box_lo), st.vector(*setup.scheme.period)

    def end_of_step(self, Y, dt):
        self.launcher.row_launch(hydro.wrap_positions, inputs=[Y, self.box_lo, self.period])
