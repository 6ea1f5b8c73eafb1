"""python -m pdflow: see pdflow.cli."""

from pdflow.cli import guarded_main

if __name__ == "__main__":
    guarded_main()
