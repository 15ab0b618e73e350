from privreal_cli.app import main

main()
