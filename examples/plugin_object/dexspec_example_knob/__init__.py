"""An example dexspec asset plugin (docs/plugins.md): the ``knob`` object type is built in ``knob.py``."""
