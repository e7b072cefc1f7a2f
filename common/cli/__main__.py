"""`python -m common.cli` runs the plumeforge command line."""

from common.cli import main

main()
