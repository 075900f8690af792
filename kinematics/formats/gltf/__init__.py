"""glTF 2.0 files (``.glb``, ``.gltf``): a skeleton as a skin of joint nodes, motions as animations.

Conventions, both ways: metres and y up, as glTF requires (the writer scales
from the file's unit and turns Z-up files upright, :mod:`.write`); a node
per joint named as the source names it (End Sites ``<joint>_end``); frame k
of a motion at k / rate seconds; joint rotations as quaternions. The reader
is :mod:`.read`, the container and its checks :mod:`.container`.
"""

GLB_SUFFIX = ".glb"
"""A binary glTF file."""
GLTF_SUFFIX = ".gltf"
"""A glTF JSON file (the data in it, in a ``data:`` URI, or in files beside it)."""
