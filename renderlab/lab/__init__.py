"""The lab page: ``renderlab lab [SCENE or FOLDER ...] [--port 8765]``.

A local web app on 127.0.0.1 (Starlette on uvicorn) to change a scene's methods, samples,
lights and materials through a form derived from the schema and the registries, and see
the render, its Mitsuba reference, the error heatmap, the metrics, the explain figures and
a time-against-error plot per scene (log-log, a legend by method, a table of its points;
each time the warm median of :func:`renderlab.pipeline.time_render`).

A folder given lists its own scene files, not its sub-folders' (``configs/`` leaves out
the benchmarks of ``configs/bench/``; ``paths.py`` says why).

``paths.py`` (what may be read and served), ``forms.py`` (the controls, overrides and error
lines), ``worker.py`` (the render thread: newest request wins), ``session.py`` (the job:
render, reference, compare, explain), ``plot.py`` (the points, one plot per scene),
``app.py`` (routes), ``command.py`` (the CLI), and ``static/`` (the page: plain HTML, CSS
and JS, nothing fetched from elsewhere, no inline script or handler, which its
Content-Security-Policy would block).
"""
