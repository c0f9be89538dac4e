"""Every HDF5 group and attribute name the project writes, in one place (dex-net's rule)."""

# attributes on every artifact's root
ATTR_STAGE = "stage"
ATTR_SCHEMA = "schema_version"
ATTR_KEY = "key"
ATTR_CONFIG = "config"
ATTR_CREATED = "created"
ATTR_VERSION = "rrg_version"
ATTR_COMPLETE = "complete"

# --- geometry: signed-distance fields (stage "sdf") ---------------------------------------
SDF_GROUP = "sdf"  # group holding one field
SDF_ORIGIN = "origin"  # attr (3,): centre of voxel (0, 0, 0), object frame, m
SDF_SPACING = "spacing"  # attr: voxel size, m
SDF_VALUES = "values"  # dataset (nx, ny, nz) float32: signed distance, negative inside
SDF_NORMALS = "normals"  # dataset (nx, ny, nz, 3) float32: outward normal of the closest surface point

# --- wrt: Ω tables and observation clusters (stage "omega") --------------------------------
OMEGA_TABLE = "omega"  # group: per-cell simulated outcomes (arrays named after OmegaTable fields)
OMEGA_CLUSTERS = "clusters"  # group: observation clusters (arrays named after ClusterSet fields)
OMEGA_WRT = "wrt"
OMEGA_KIND = "kind"
OMEGA_E0 = "e0"
OMEGA_GRID = "grid"
CLUSTERS_INITIAL = "clusters_initial"
CLUSTERS_PRUNED = "clusters_pruned"
CLUSTERS_FINAL = "clusters_final"
# root attr (str) of a WRT left out of planning (it never touches the object anywhere on the
# grid): the reason; such an artifact holds no groups, and records the miss so it is not
# simulated again
OMEGA_SKIPPED = "skipped"
OMEGA_CELLS = "n_cells"  # root attr (int) of a skipped WRT: the grid poses simulated

# --- finite: chapter-2 models and policies (stages "finite", "policy") ---------------------

# --- backends: convex decomposition of an object for physics (stage "collision") ----------
COLLISION_GROUP = "collision"  # group holding the convex pieces of one mesh
COLLISION_VERTICES = "vertices"  # dataset (n, 3) float64: every hull's vertices, object frame, m
COLLISION_OFFSETS = "offsets"  # dataset (h + 1,) int64: hull i is vertices[offsets[i]:offsets[i+1]]
FINITE_MODEL = "model"            # group: T, O, R, start (datasets); states/actions/observations (attrs)
FINITE_POLICY = "policy"          # group: vectors, actions (datasets)
FINITE_SUMMARY = "summary"        # attr (JSON): counts, bounds, timings, seed
FINITE_ARRAYS = ("T", "O", "R", "start")
FINITE_TIME_LIMITED = "hsvi_stopped_on_time"  # root attr (bool): HSVI ran out of time before ε

# --- wrt: the transition model and goal mask fitted to a world (stage "calibration") -------
CAL_SETTINGS = "settings"  # attr (JSON): level, trials, goal_trials, seed, starting parameters
CAL_RESULT = "result"  # attr (JSON): fitted parameters, log-likelihoods, goal scale, agreement
CAL_MOVES = "moves"  # group: one row per WRT execution
CAL_MOVE_WRT = "wrt"  # dataset (n,) str: the WRT run
CAL_MOVE_BEFORE = "before"  # dataset (n, 3): the object's pose before, world
CAL_MOVE_AFTER = "after"  # dataset (n, 3): after
CAL_PUSH_POS = "push_pos"  # dataset (p, 3): every move's reported pushes, concatenated
CAL_PUSH_NRM = "push_nrm"  # dataset (p, 3)
CAL_PUSH_STAGE = "push_stage"  # dataset (p,) int: 0 the arm, 1 + i finger i
CAL_PUSH_OFFSETS = "push_offsets"  # dataset (n + 1,): move i's pushes are rows offsets[i]:offsets[i+1]
CAL_GOAL = "goal"  # group: the goal WRT's map
CAL_GOAL_REL = "rel"  # dataset (g, 3): relative pose e⁻¹·w before the grasp
CAL_GOAL_WORLD = "world"  # dataset (g,) bool: the world's judge
CAL_GOAL_OUTCOME = "outcome"  # dataset (g,) str
CAL_GOAL_CONTACTS = "contacts_ok"  # dataset (g,) bool: the App. C simulation has the contacts
CAL_GOAL_SQUEEZED = "squeezed"  # dataset (g,) bool: the fingers closed on opposite sides
CAL_GOAL_AFTER = "after"  # dataset (g, 3): relative pose once the fingers closed (NaN: not run)
