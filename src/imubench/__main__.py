from imubench.cli.main import main

raise SystemExit(main())
