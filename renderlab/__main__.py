from renderlab.cli import main

raise SystemExit(main())
