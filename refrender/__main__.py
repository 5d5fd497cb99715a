from refrender.cli import main

raise SystemExit(main())
