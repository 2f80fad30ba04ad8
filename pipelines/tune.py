"""The fair gain search; the same as the ``lt-tune`` console script."""

from lt.stages.tune import main

if __name__ == "__main__":
    main()
