"""The ``oapp-sumo`` command line: the one place where the layers are wired together."""
