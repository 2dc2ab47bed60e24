from haptic_drake.cli import main

raise SystemExit(main())
