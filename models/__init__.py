"""Model files of haptic-drake (Barrett hand, YCB objects) and their Drake package.xml.

This folder is importable as ``haptic_drake_models`` so that an editable install and a
built wheel both find the files from this module's ``__file__``.
"""
