"""Robot files: TOML documents with units, one dialect for every robot kind.

``base`` holds the strict pydantic base, the quantity-or-parameter field type and the one mapping of a
pydantic error to an ``InputError``; ``document`` reads a file and sets fields by name (``--set``,
``sweep --over``); one module per kind turns a document into SI model objects: ``frame`` (with
``frame_robot`` and ``walker`` for the drive and the walking robot's parts) and ``chain`` (chains of
DEA/NiTi blocks, fingers and grippers). Parsing needs pydantic and pint only, so a bad file is refused
before JAX is imported.
"""
