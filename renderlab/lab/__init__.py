"""The lab page: ``renderlab lab [SCENE or FOLDER ...] [--port 8765]``.

A local web app on 127.0.0.1 (Starlette on uvicorn) to change a scene's methods, samples,
lights and materials through a form derived from the schema and the registries, and see
the render, its Mitsuba reference, the error heatmap, the metrics, the explain figures and
a time-against-error plot of the session's renders.

``paths.py`` (what may be read and served), ``forms.py`` (the controls, overrides and error
lines), ``worker.py`` (the render thread: newest request wins), ``session.py`` (the job:
render, reference, compare, explain), ``app.py`` (routes), ``command.py`` (the CLI), and
``static/`` (the page: plain HTML, CSS and JS, nothing fetched from elsewhere).
"""
