"""bikeid_core: the equations and algorithms behind the bikeid book.

Rider control identification in bicycling (Schwab, de Lange, Happee & Moore,
Multibody System Dynamics, 2013; de Lange's MSc thesis, TU Delft 2011),
re-derived and checked.

Modules are imported bottom-up: ``config``/``results`` and the models
(``whipple``, ``rider``, ``loop``) at the bottom, identification and design
above them. Import the submodules you need, e.g.
``from bikeid_core import whipple``.
"""
__version__ = "0.1.0"
