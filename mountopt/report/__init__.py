"""Reports: terminal text, JSON documents and plots."""
