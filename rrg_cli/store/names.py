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

# --- wrt: Ω tables and observation clusters (stage "omega") --------------------------------

# --- finite: chapter-2 models and policies (stages "finite", "policy") ---------------------
