"""The application: the ``ropeway`` command line and its commands (the top floor).

A thin layer over validation.api (run, validate) and the cable way's command.
"""
