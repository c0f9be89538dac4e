"""The PyBullet world's behaviour version (no pybullet import: read without starting Bullet).

Bump WORLD_VERSION whenever a change alters what the world does — its physics constants, how
the sensors are read, how the arm and fingers move, the judge's facts — so that calibrations
made in the old world are redone (``backends.world_fingerprint``). 2: sensors read once the
hand has come to rest; one reorientation rule (two fingers holding). 3: guarded moves at
5 cm/s (control.GUARDED_SPEED), not 24 cm/s. 4: the squeeze's worm drive (control.WORM_HOLD).
5: collision hulls by CoACD (collision.COACD), within 2 mm of the mesh, not V-HACD's (4–6.5 mm
outside it). 6: CoACD at concavity 0.04, not 0.02 (half the hulls; 0.02's made a taperoll grasp
2.2× slower), hulls re-cut by their surface's bulge, not their volume's. 7: a decomposition
stands on one foot (collision.footed: its lowest 2 mm one slab, not a contact manifold per
piece; the giant teacup's step 0.65 → 0.12 ms); guarded moves stride at ARM_SPEED farther than
control.FAST_CLEARANCE from the object.
"""

WORLD_VERSION = 7
