from compacta.cli.dispatch import main

raise SystemExit(main())
