"""``python -m oapp_sumo``: the ``oapp-sumo`` command line."""

from oapp_sumo.cli.main import main

main()
