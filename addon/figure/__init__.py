"""Publication figures around volplot renders (matplotlib)."""
