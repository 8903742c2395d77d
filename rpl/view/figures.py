"""The plotly figures of a page: the top-down map, the Gantt timeline, an ARPlace's heat map.

Each figure is a plain dict (`data`, `layout`) ready for `Plotly.newPlot`; the map's and the
timeline's `layout.meta` tell the page's glue which traces it changes when a task or an event
is chosen.
"""

from __future__ import annotations

from rpl.view.places import PlaceMap
from rpl.view.scene import Scene
from rpl.view.timeline import EVENT_KINDS, EventMark, TaskRow

STATUS_COLOURS = {"done": "#2e9d4f", "failed": "#d62728", "evaporated": "#9e9e9e",
                  "running": "#e6a700", "created": "#e6a700"}
EVENT_STYLES = {"object-perceived": ("circle", "#1f77b4"), "location-resolved": ("star", "#9467bd"),
                "location-redirected": ("triangle-right", "#ff7f0e"), "collision": ("x", "#8c564b"),
                "object-lifted": ("triangle-up", "#17becf"), "object-dropped": ("triangle-down", "#e377c2"),
                "failure": ("x-thin-open", "#d62728")}
OUTLINE_COLOURS = {"table": ("rgba(160,120,70,0.35)", "#8a6a3a"), "wall": ("rgba(90,90,90,0.5)", "#555555")}
PLACE_SCALE = [[0.0, "#d73027"], [0.5, "#fee08b"], [1.0, "#1a9850"]]
"""Red (P 0) to green (P 1), as the paper's ARPlace figures."""
MAX_BARS = 1000
"""Up to this many tasks the timeline draws bars; beyond, line segments (much faster to draw)."""
TIMELINE_ROWS = 32
"""Rows of the timeline in view at first; the rest are a pan away."""


def _axis_equal(layout: dict) -> dict:
    layout["yaxis"] = {**layout.get("yaxis", {}), "scaleanchor": "x", "scaleratio": 1}
    return layout


def map_figure(scene: Scene, places: list[PlaceMap]) -> dict:
    """The top-down map: tables, walls, objects true and believed (ellipses), the robot's true and
    believed path, its stands, the places (shown when chosen; `layout.meta.places` lists their
    traces in the order of `places`), and the two highlight traces."""
    data: list[dict] = []
    for kind, name, xs, ys in scene.outlines:
        fill, line = OUTLINE_COLOURS[kind]
        data.append({"type": "scatter", "x": xs, "y": ys, "mode": "lines", "fill": "toself",
                     "fillcolor": fill, "line": {"color": line, "width": 1}, "name": name,
                     "hoverinfo": "name", "showlegend": False})
    place_traces = []
    for place in places:
        place_traces.append(len(data))
        data.append(place_trace(place, visible=False))
    r = scene.robot
    data.append({"type": "scatter", "x": r.x, "y": r.y, "mode": "lines+markers", "name": "robot (true)",
                 "line": {"color": "#333333", "width": 2}, "marker": {"size": 4},
                 "text": [f"t {t:.1f} s" for t in r.t], "hoverinfo": "text+name"})
    b = scene.believed_robot
    data.append({"type": "scatter", "x": b.x, "y": b.y, "mode": "lines", "name": "robot (believed)",
                 "line": {"color": "#777777", "width": 1, "dash": "dot"}, "hoverinfo": "skip"})
    for name, path in scene.objects.items():
        data.append({"type": "scatter", "x": path.x[:1] + path.x[-1:], "y": path.y[:1] + path.y[-1:],
                     "mode": "markers+text", "name": f"{name} (true)", "text": [name, ""],
                     "textposition": "top right", "marker": {"symbol": "square", "size": 9, "color": "#444"},
                     "legendgroup": "objects", "showlegend": False, "hoverinfo": "name"})
    ex, ey, mx, my, text = [], [], [], [], []
    for belief in scene.beliefs:
        ex += belief.outline[0] + [None]
        ey += belief.outline[1] + [None]
        mx.append(belief.mean[0])
        my.append(belief.mean[1])
        text.append(f"{belief.name} believed at t {belief.time:.1f} s")
    data.append({"type": "scatter", "x": ex, "y": ey, "mode": "lines", "name": "beliefs (2σ)",
                 "line": {"color": "#1f77b4", "width": 1}, "hoverinfo": "skip"})
    data.append({"type": "scatter", "x": mx, "y": my, "mode": "markers", "name": "belief means",
                 "marker": {"color": "#1f77b4", "size": 5}, "text": text, "hoverinfo": "text",
                 "showlegend": False})
    stands = scene.stands
    data.append({"type": "scatter", "x": [s.pose[0] for s in stands], "y": [s.pose[1] for s in stands],
                 "mode": "markers", "name": "stands", "customdata": [s.task for s in stands],
                 "marker": {"symbol": "star", "size": 12, "color": "#9467bd", "line": {"width": 1}},
                 "text": [f"task {s.task}: stand ({s.strategy}, P {'?' if s.p is None else f'{s.p:.2f}'})"
                          for s in stands], "hoverinfo": "text"})
    highlight = len(data)
    data.append({"type": "scatter", "x": [], "y": [], "mode": "lines+markers", "name": "chosen task",
                 "line": {"color": "#ff7f0e", "width": 5}, "marker": {"size": 6}, "hoverinfo": "skip"})
    data.append({"type": "scatter", "x": [], "y": [], "mode": "markers", "name": "chosen event",
                 "marker": {"symbol": "circle-open", "size": 22, "color": "#ff7f0e", "line": {"width": 3}},
                 "hoverinfo": "skip"})
    layout = {"margin": {"l": 40, "r": 10, "t": 30, "b": 30}, "title": {"text": "map (top-down, m)", "x": 0.01},
              "legend": {"orientation": "h", "y": -0.08}, "hovermode": "closest", "dragmode": "pan",
              "meta": {"highlight": highlight, "event": highlight + 1,
                       "places": place_traces},
              "xaxis": {"zeroline": False}, "yaxis": {"zeroline": False}}
    return {"data": data, "layout": _axis_equal(layout)}


def place_trace(place: PlaceMap, visible: bool = True) -> dict:
    """The heat map of one ARPlace in the world frame (markers when its grid is not axis-aligned)."""
    name = f"ARPlace of task {place.task}"
    if place.regular:
        return {"type": "heatmap", "x": place.xs, "y": place.ys, "z": place.z, "zmin": 0, "zmax": 1,
                "colorscale": PLACE_SCALE, "name": name, "visible": visible, "showscale": visible,
                "colorbar": {"title": {"text": "P"}, "len": 0.6}, "hovertemplate": "P %{z:.2f}<extra></extra>"}
    return {"type": "scatter", "x": place.xs, "y": place.ys, "mode": "markers", "name": name,
            "visible": visible, "marker": {"color": place.z[0], "cmin": 0, "cmax": 1, "colorscale": PLACE_SCALE,
                                           "size": 5, "symbol": "square"}}


def place_figure(place: PlaceMap, scene: Scene) -> dict:
    """One ARPlace as its own figure: the heat map, the tables, the chosen and the best cell."""
    data = [{"type": "scatter", "x": xs, "y": ys, "mode": "lines", "line": {"color": "#8a6a3a", "width": 1},
             "hoverinfo": "skip", "showlegend": False} for _, _, xs, ys in scene.outlines]
    data.append(place_trace(place))
    data.append({"type": "scatter", "x": [place.chosen[0]], "y": [place.chosen[1]], "mode": "markers",
                 "name": "chosen by the run", "marker": {"symbol": "star", "size": 14, "color": "#9467bd",
                                                         "line": {"width": 1, "color": "white"}}})
    data.append({"type": "scatter", "x": [place.best[0]], "y": [place.best[1]], "mode": "markers",
                 "name": "best computed again", "marker": {"symbol": "x-thin-open", "size": 12,
                                                           "color": "black", "line": {"width": 2}}})
    for name, belief in _grasped(place, scene):
        data.append({"type": "scatter", "x": belief.outline[0], "y": belief.outline[1], "mode": "lines",
                     "line": {"color": "#1f77b4"}, "name": f"{name} belief", "showlegend": False})
    pad = 0.3
    xs = [v for v in place.xs] + [place.chosen[0]]
    ys = [v for v in place.ys] + [place.chosen[1]]
    layout = {"margin": {"l": 40, "r": 10, "t": 10, "b": 30}, "height": 320, "showlegend": False,
              "xaxis": {"range": [min(xs) - pad, max(xs) + pad]},
              "yaxis": {"range": [min(ys) - pad, max(ys) + pad]}}
    return {"data": data, "layout": _axis_equal(layout)}


def _grasped(place: PlaceMap, scene: Scene):
    """The last belief before the place of each object it is for."""
    for name, _ in place.grasps:
        seen = [b for b in scene.beliefs if b.name == name and b.time <= place.time]
        if seen:
            yield name, seen[-1]


def timeline_figure(rows: list[TaskRow], marks: list[EventMark], end: float) -> dict:
    """The Gantt timeline: a bar per task (a trace per status) and the events as markers."""
    data: list[dict] = []
    bars = len(rows) <= MAX_BARS
    for status, colour in STATUS_COLOURS.items():
        mine = [r for r in rows if r.status == status]
        if mine:
            data.append(_bars(status, colour, mine, end) if bars else _segments(status, colour, mine))
    row_of = {r.id: r.row for r in rows}
    for kind in EVENT_KINDS:
        mine = [m for m in marks if m.kind == kind and m.task in row_of]
        if not mine:
            continue
        symbol, colour = EVENT_STYLES[kind]
        data.append({"type": "scatter", "mode": "markers", "name": kind, "x": [m.time for m in mine],
                     "y": [row_of[m.task] for m in mine], "customdata": [-1 - m.index for m in mine],
                     "marker": {"symbol": symbol, "size": 11, "color": colour, "line": {"width": 1, "color": "white"}},
                     "hovertext": [_short(m.text) + f"<br>t {m.time:.2f} s" for m in mine], "hoverinfo": "text"})
    shown = min(len(rows), TIMELINE_ROWS)
    layout = {"barmode": "overlay", "margin": {"l": 260, "r": 10, "t": 30, "b": 30},
              "title": {"text": "timeline (simulated s)", "x": 0.01}, "hovermode": "closest", "dragmode": "pan",
              "height": 120 + 18 * shown, "legend": {"orientation": "h", "y": -0.12},
              "xaxis": {"range": [0, max(end, 1e-3) * 1.02]},
              "yaxis": {"range": [shown - 0.5, -0.5], "tickvals": [r.row for r in rows],
                        "ticktext": [_tick(r) for r in rows], "tickfont": {"size": 10}},
              "shapes": [], "meta": {"rows": len(rows)}}
    return {"data": data, "layout": layout}


def _bars(status: str, colour: str, rows: list[TaskRow], end: float) -> dict:
    """The tasks of one status as horizontal bars (a bar is an SVG element of its own)."""
    return {"type": "bar", "orientation": "h", "name": status, "y": [r.row for r in rows],
            "base": [r.start for r in rows], "x": [max(r.duration, end * 0.002) for r in rows],
            "customdata": [r.id for r in rows], "marker": {"color": colour},
            "hovertext": [_hover(r) for r in rows], "hoverinfo": "text"}


def _segments(status: str, colour: str, rows: list[TaskRow]) -> dict:
    """The tasks of one status as thick line segments, one SVG path for all (for many tasks);
    each segment has a point at its start, middle and end to choose it by (its tooltip, at the
    middle, gives its id and times: its goal is the row's label)."""
    x: list = []
    y: list = []
    ids: list = []
    text: list = []
    for r in rows:
        x += [r.start, (r.start + r.end) / 2, r.end, None]
        y += [r.row] * 3 + [None]
        ids += [r.id] * 3 + [None]
        text += ["", f"{r.id}: {r.start:.2f}-{r.end:.2f} s", "", None]
    return {"type": "scatter", "mode": "lines", "name": status, "x": x, "y": y, "customdata": ids,
            "line": {"color": colour, "width": 9}, "hovertext": text, "hoverinfo": "text"}


def _hover(r: TaskRow) -> str:
    return f"{r.id}: {r.label}<br>{r.start:.2f}-{r.end:.2f} s ({r.duration:.2f} s)"


def _tick(row: TaskRow) -> str:
    text = f"{row.id} {'·' * row.depth}{row.label}"
    return text if len(text) <= 42 else text[:41] + "…"


def _short(text: str, width: int = 100) -> str:
    return text if len(text) <= width else text[: width - 3] + "..."
