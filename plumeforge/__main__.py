"""`python -m plumeforge` runs the plumeforge command line."""

from plumeforge.cli import main

main()
