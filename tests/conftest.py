import os
from pathlib import Path

# Trained artefacts (the FK warm-start networks) are cached per checkout, so a test run
# never depends on a user's cache and a second run reuses the first one's training.
os.environ.setdefault("LT_CACHE_DIR", str(Path(__file__).resolve().parent.parent / ".lt_cache"))
