from __future__ import annotations

from bonepose.peers.solvers import PEERS as PEERS
from bonepose.peers.solvers import reconstruct_peer as reconstruct_peer

__all__ = ["PEERS", "reconstruct_peer"]
