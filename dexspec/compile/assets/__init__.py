"""The paper's shipped assets: procedural MJCF generators for its robots (``robots/``: D'Claw, Allegro, Sawyer arm
with the D'Claw) and objects (``objects/``: valve and its foam variant, box, door).

They are used like any user asset: each is registered by name in the one catalogue (``dexspec/schema/catalog.py``,
``register_asset``) with the dotted path of its module, whose ``build(spec)`` returns ``RobotParts`` or
``ObjectParts``; ``compile/model.py`` imports it lazily from there and branches on no name.
"""
