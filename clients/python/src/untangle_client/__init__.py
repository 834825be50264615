"""Python client of the ``untangle`` sidecar, which keeps simulated cloth untangled.

Start the daemon (``untangle serve --session demo``), then::

    import untangle_client as uc
    with uc.Client(session="demo", timeout=2.0) as c:
        c.set_mesh(triangles, uv, mass=m, dt=0.002)  # (T, 3) integers, (V, 2) floats; m a float or (V,)
        r = c.step(positions, frame=i)     # (V, 3) floats; waits for this frame's answer
        r.forces, r.velocities, r.displacements  # (V, 3) float32: one correction, three forms
        r.flags                            # (V,) uint32; nonzero = switch CCD off here
        r.status                           # "ok", or the name of the error
        r.report                           # units, path counts, intersecting_pairs, timings_ms

``uc.read_obj(path)`` reads an OBJ file into the arrays ``set_mesh`` and ``step`` take.

The wire protocol is ``proto/PROTOCOL.md`` of the untangle repository; :mod:`untangle_client.wire`
holds its types.
"""

from . import wire
from .obj import ObjError, ObjMesh, parse_obj, read_obj
from .client import (
    Client,
    ForeignSessionError,
    MeshRejectedError,
    NoDaemonError,
    ProtocolError,
    StepResult,
    UntangleError,
)

__all__ = [
    "Client",
    "ForeignSessionError",
    "MeshRejectedError",
    "NoDaemonError",
    "ObjError",
    "ObjMesh",
    "ProtocolError",
    "StepResult",
    "UntangleError",
    "parse_obj",
    "read_obj",
    "wire",
]
__version__ = "0.1.0"
