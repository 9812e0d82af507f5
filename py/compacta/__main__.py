from compacta.cli import main

raise SystemExit(main())
