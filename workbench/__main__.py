"""``python -m workbench`` is the ``workbench`` command."""

if __name__ == "__main__":
    try:
        from workbench.cli import main
    except KeyboardInterrupt:  # Ctrl-C while the command line is imported
        raise SystemExit(130) from None
    raise SystemExit(main())
