"""The one exception the web app's handlers raise for a request they refuse: its HTTP status
and a one-line message, which refrender.web.server sends as JSON. Its own module so that
refrender.web.app and refrender.web.validate (which app installs) both import it from below."""


class HttpError(Exception):
    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status
