"""The paper's scenario: PF-CS, PF-SP and PF-OAPP, the claims, the report and the variant sweep."""
