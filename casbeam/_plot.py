"""Private plotting helper shared by the stages that draw (matplotlib imported lazily)."""

#: SI unit of each study parameter, for axis labels and the CLI's tables ("-": none)
UNITS = {"tension": "N", "tip_mass": "kg", "tip_force_x": "N", "tip_force_y": "N",
         "tip_moment": "N m", "E": "Pa", "rho": "kg/m^3", "gravity": "m/s^2", "anchor_x": "m",
         "anchor_y": "m", "d_root": "m", "d_tip": "m", "cable_stiffness": "N/m", "nu": "-"}


def axes(ax=None, *, projection=None, **subplot_kw):
    """Return ``ax``, or a new Axes (``projection="3d"`` for mode shapes) when it is None."""
    if ax is None:
        import matplotlib.pyplot as plt

        if projection is not None:
            subplot_kw["subplot_kw"] = {"projection": projection}
        _, ax = plt.subplots(**subplot_kw)
    return ax
