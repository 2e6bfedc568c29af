"""What a gait lab reads from a trial beyond the poses, one job per module.

- :mod:`.progression`: the direction of progression (travel, or facing on a treadmill), or a given one;
- :mod:`.events`: heel strikes and toe offs from the markers (Zeni et al. 2008), from force plates
  (a GRF ``.mot`` or a C3D's platforms), and from a C3D's EVENT section.
"""
