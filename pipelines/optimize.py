"""The GA design stage; the same as the ``lt-optimize`` console script."""

from lt.stages.optimize import main

if __name__ == "__main__":
    main()
