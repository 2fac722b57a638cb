"""Problems as plain data (JSON) and back."""
