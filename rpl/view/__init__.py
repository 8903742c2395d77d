"""Pictures of runs for people: a self-contained web page of a trace or a transformation, and a
video of a projection.

- `rpl.view.timeline`: the tasks and events of a trace as rows and markers (pure Python).
- `rpl.view.scene`: the world's map and what the trace says moved on it (pure Python).
- `rpl.view.places`: the ARPlace behind each `location-resolved`, computed again.
- `rpl.view.figures`: plotly figures of the map, the timeline and the places.
- `rpl.view.page`: the pages (jinja2 templates, plotly's bundle inlined), written atomically.
- `rpl.view.video`: frames of a projection from a chase camera, encoded with imageio.

plotly, jinja2 and imageio are imported only when a page or a video is made.
"""
