"""capermoma_bt.perception"""
