"""`python -m plumeforge.cli` runs the plumeforge command line."""

from plumeforge.cli import main

main()
