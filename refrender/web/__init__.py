"""refrender serve: the original's interaction in a browser (docs/explain.md, "refrender serve").

app.py answers requests (routes, parameters, errors) without any socket; server.py puts it
on the standard library's ThreadingHTTPServer; static/ holds the page.
"""
