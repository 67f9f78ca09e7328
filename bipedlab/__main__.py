"""``python -m bipedlab`` runs the CLI."""

from bipedlab.cli import main

if __name__ == "__main__":  # not when a worker process (spawn) imports this module
    main()
