"""The run stage; the same as the ``lt-run`` console script."""

from lt.stages.run import main

if __name__ == "__main__":
    main()
