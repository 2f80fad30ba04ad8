"""The report stage; the same as the ``lt-report`` console script."""

from lt.stages.report import main

if __name__ == "__main__":
    raise SystemExit(main())
