"""Private plotting helper shared by the stages that draw (matplotlib imported lazily)."""


def axes(ax=None, *, projection=None, **subplot_kw):
    """Return ``ax``, or a new Axes (``projection="3d"`` for mode shapes) when it is None."""
    if ax is None:
        import matplotlib.pyplot as plt

        if projection is not None:
            subplot_kw["subplot_kw"] = {"projection": projection}
        _, ax = plt.subplots(**subplot_kw)
    return ax
