# openapi-python-client settings for scripts/client.sh. An SVG plot is bytes to a
# client: its schema is a binary string, which the generator models for
# application/octet-stream only. The event stream is text/event-stream, which the
# generator reads as text on its own. No post-hooks: the check needs no formatter.
content_type_overrides:
  image/svg+xml: application/octet-stream
post_hooks: []
