from acrobotctl.cli import main

main()
