"""capermoma_bt.mapping"""
