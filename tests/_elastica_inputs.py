"""Inputs of ``solve_elastica`` with one differentiable parameter set to a new value.

Shared by the finite-difference checks of the static derivatives (test_elastica,
test_elastica_derivative): they perturb a parameter through the public inputs only.
"""


def with_parameter(beam, inputs, param, v):
    """``(beam, kwargs)`` for ``solve_elastica`` with parameter ``param`` set to ``v``.

    ``inputs`` are the keyword arguments of the unperturbed solve (``cable``,
    ``tip_force``, ...); it is not modified.
    """
    kw = dict(inputs)
    if param in ("E", "rho", "d_root", "d_tip"):
        beam = beam.replace(**{param: v})
    elif param == "tension":
        kw["cable"] = inputs["cable"].replace(tension=v)
    elif param in ("anchor_x", "anchor_y"):
        a = list(inputs["cable"].anchor)
        a[param == "anchor_y"] = v
        kw["cable"] = inputs["cable"].replace(anchor=tuple(a))
    elif param in ("tip_force_x", "tip_force_y"):
        f = list(inputs["tip_force"])
        f[param == "tip_force_y"] = v
        kw["tip_force"] = tuple(f)
    else:
        kw[param] = v
    return beam, kw
