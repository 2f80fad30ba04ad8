"""The threshold check; the same as the ``lt-check`` console script."""

from lt.stages.check import main

if __name__ == "__main__":
    raise SystemExit(main())
