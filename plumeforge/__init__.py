"""plumeforge's composition root: the command line, and what wires the layers together.

common/ is the library (simulator, controllers, GP, GA, Infotaxis, evolution,
wire protocol); services/ (coordinator, store, REST API) and workers/ build
on it and never import each other; this package assembles them into the
``plumeforge`` commands (docs/architecture.md).
"""
