"""Every file format, one module each, and the one strict reader and atomic writer."""
