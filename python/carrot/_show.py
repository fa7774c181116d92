"""How carrot's objects show themselves in Jupyter (``_repr_html_``): a
summary table and, on a grid, the policy map and value heatmap ``carrot
plot`` draws; for a learned table with metrics, its learning curve. The
figures are carrot-plot's SVG, drawn by the native module."""

import html

import numpy as np

from . import _carrot

#: Above this many states a model's picture is not drawn (nor solved for).
MAX_DRAWN_STATES = 10_000


def _table(title, rows):
    body = "".join(
        "<tr><th style='text-align:left'>%s</th><td style='text-align:left'>%s</td></tr>"
        % (html.escape(str(k)), html.escape(str(v)))
        for k, v in rows
    )
    return "<table><caption style='text-align:left'><b>%s</b></caption>%s</table>" % (html.escape(title), body)


def _names(names, most=8):
    shown = ", ".join(names[:most])
    return shown + (", ... (%d)" % len(names) if len(names) > most else "")


def grid_svg(model, values, policy):
    """The policy map and value heatmap of a grid model, SVG text; None when the model is no grid."""
    if model.states > MAX_DRAWN_STATES:
        return None
    return _carrot._svg_grid(
        model, np.ascontiguousarray(values, dtype=np.float64), np.ascontiguousarray(policy, dtype=np.int64)
    )


def _is_grid(model):
    zeros = np.zeros(model.states)
    return model.states <= MAX_DRAWN_STATES and grid_svg(model, zeros, zeros.astype(np.int64)) is not None


def mdp_html(model):
    rows = [
        ("states", "%d (%s)" % (model.states, _names(model.state_names))),
        ("actions", "%d (%s)" % (model.actions, _names(model.action_names))),
        ("outcomes", model.transitions_count),
        ("terminal states", int(np.count_nonzero(model.terminal))),
        ("discount", model.discount),
        ("time limit", model.time_limit if model.time_limit is not None else "none"),
        ("percepts", model.percepts if model.percepts is not None else "none"),
    ]
    out = _table("carrot.Mdp %s" % model.name, rows)
    if _is_grid(model):
        from . import solve

        s = solve(model)
        out += "<p>the optimal policy and its values:</p>" + grid_svg(model, s["V"], s["policy"])
    return out


def solution_html(solution, model):
    keys = ("method", "stop", "converged_by", "iterations", "residual", "discount", "horizon", "start_value")
    out = _table("carrot.solve: %s" % model.name, [(k, solution.get(k)) for k in keys if k in solution])
    svg = grid_svg(model, solution["V"], solution["policy"])
    return out + (svg or "")


def learned_html(learned, model):
    s = learned.summary
    rows = [("seed", learned.seed), ("algorithm", s.get("algorithm")),
            ("episodes", len(learned.metrics["episode"])), ("Q", "%d x %d" % learned.q.shape)]
    grade = s.get("grade") or {}
    for key in ("policy_value", "optimal_value", "ratio"):
        if key in grade:
            rows.append((key, grade[key]))
    out = _table("carrot.Learned", rows)
    returns = np.ascontiguousarray(learned.metrics["return"], dtype=np.float64)
    if returns.size:
        lengths = np.ascontiguousarray(learned.metrics["length"], dtype=np.uint64)
        out += _carrot._svg_curve("%s, seed %d" % (s.get("algorithm", "learned"), learned.seed), returns, lengths)
    if model is not None and learned.q.shape == (model.states, model.actions):
        svg = grid_svg(model, learned.q.max(axis=1), learned.q.argmax(axis=1))
        out += svg or ""
    return out
